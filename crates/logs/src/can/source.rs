//! A CAN log as rows of named channels: the signals asked for (`MESSAGE.SIGNAL`, or a
//! `SIGNAL` name only one message has) decoded from their messages' frames and put onto one
//! message's clock by [`crate::align`].
//!
//! Opening reads the DBC, then pre-scans the log's first 10 s (at most 500,000 frames) to
//! measure each mapped message's period and to pick the clock: the message named by
//! [`CanOptions::clock`], else the fastest mapped one (a tie goes to the one whose first frame
//! came last, the end of the bus cycle, so that the others' frames of the same cycle are in
//! its rows). If no mapped message is in that window while the log has frames, the DBC does
//! not match the log: a named error, before any replay.

use super::LogFormat;
use super::blf::BlfReader;
use super::dbc::{Database, Lookup, MessageDef};
use super::frame::{Frame, FrameReader};
use super::signal::Layout;
use super::text::{Dialect, TextReader};
use crate::align::Aligner;
use crate::{Alignment, LogError, RowSource};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Pre-scan window: seconds of log, frames.
const SCAN_SECONDS: f64 = 10.0;
const SCAN_FRAMES: u64 = 500_000;
/// Periods within this ratio are a tie for the clock.
const TIE: f64 = 1.02;
/// A frame this much earlier than the one before it is an error (logs of several buses may
/// interleave by a little; that much is taken as simultaneous).
const BACKWARDS_TOLERANCE: f64 = 1e-3;

/// Choices for reading a CAN log.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CanOptions {
    /// Only frames of this bus (1-based); `None`: every bus.
    pub bus: Option<u8>,
    /// The message (by name) whose frames clock the rows; `None`: the fastest mapped one.
    pub clock: Option<String>,
}

/// One source of the aligner: a message, or one multiplexed value of it.
struct Src {
    message: usize,
    mux: Option<u64>,
    /// (layout, factor, offset) of each of its signals asked for, in its column order.
    signals: Vec<(Layout, f64, f64)>,
    /// Payload bytes its signals need (the multiplexor's included).
    needs: usize,
    label: String,
}

/// The rows of a CAN log.
pub struct CanSource {
    log: PathBuf,
    dbc: PathBuf,
    reader: Box<dyn FrameReader>,
    options: CanOptions,
    columns: Vec<String>,
    db: Database,
    /// Sources by (id, extended): their indices.
    by_id: HashMap<(u32, bool), Vec<usize>>,
    srcs: Vec<Src>,
    seen: Vec<bool>,
    aligner: Aligner,
    clock: String,
    frame: Frame,
    values: Vec<f64>,
    last_t: f64,
    done: bool,
    rows_hint: Option<u64>,
}

fn reader(path: &Path) -> Result<Box<dyn FrameReader>, LogError> {
    Ok(match LogFormat::of(path) {
        Some(LogFormat::Blf) => Box::new(BlfReader::open(path)?),
        Some(LogFormat::Asc) => Box::new(TextReader::open(path, Dialect::Asc)?),
        Some(LogFormat::Candump) => Box::new(TextReader::open(path, Dialect::Candump)?),
        None => {
            return Err(LogError::Malformed {
                path: path.to_path_buf(),
                reason: "unknown CAN log format (expected .blf, .asc or a candump .log)".into(),
            });
        }
    })
}

/// Opens the CAN log `log` with the DBC file `dbc` for the channels `channels` (DBC signal
/// names), after the time (named `time`), as [`CanSource::open`].
pub fn open(
    log: &Path,
    dbc: &Path,
    options: &CanOptions,
    time: &str,
    channels: &[&str],
) -> Result<Box<dyn RowSource>, LogError> {
    Ok(Box::new(CanSource::open(
        log, dbc, options, time, channels,
    )?))
}

impl CanSource {
    /// Opens the CAN log `log` with the DBC file `dbc`: the rows hold the time (named
    /// `time`), then `channels`, each a DBC signal. A signal the DBC does not have is a
    /// [`LogError::MissingChannel`] naming the DBC; one it cannot decode a
    /// [`LogError::Channel`]; a log without any frame of the mapped messages in its first
    /// 10 s a [`LogError::Mismatch`] naming the log and the DBC.
    pub fn open(
        log: &Path,
        dbc: &Path,
        options: &CanOptions,
        time: &str,
        channels: &[&str],
    ) -> Result<CanSource, LogError> {
        let db = Database::load(dbc)?;
        Self::with_database(log, dbc, db, reader, options, time, channels)
    }

    /// As [`CanSource::open`], with the DBC parsed and frame readers from `reader` (opened
    /// twice: the pre-scan, then the rows).
    pub fn with_database(
        log: &Path,
        dbc: &Path,
        db: Database,
        reader: impl Fn(&Path) -> Result<Box<dyn FrameReader>, LogError>,
        options: &CanOptions,
        time: &str,
        channels: &[&str],
    ) -> Result<CanSource, LogError> {
        let channel_error = |path: &Path, channel: &str, reason: String| LogError::Channel {
            path: path.to_path_buf(),
            channel: channel.to_string(),
            reason,
        };
        // Each channel's (message, signal), then the sources.
        let mut srcs: Vec<Src> = Vec::new();
        let mut cols: Vec<Vec<usize>> = Vec::new();
        for (col, name) in channels.iter().enumerate() {
            let (mi, si) = db.find(name).map_err(|e| match e {
                Lookup::Missing => LogError::MissingChannel {
                    path: dbc.to_path_buf(),
                    channel: name.to_string(),
                    present: db.names(),
                },
                Lookup::Ambiguous(msgs) => channel_error(
                    dbc,
                    name,
                    format!(
                        "is a signal of messages {}: name it MESSAGE.SIGNAL",
                        msgs.join(" and ")
                    ),
                ),
            })?;
            let Some(msg) = db.messages.get(mi) else {
                continue;
            };
            let Some(sig) = msg.signals.get(si) else {
                continue;
            };
            let layout = sig.layout.clone().map_err(|why| {
                channel_error(
                    dbc,
                    name,
                    format!("signal {}.{}: {why}", msg.name, sig.name),
                )
            })?;
            let mux_needs = match (&msg.mux, sig.mux) {
                (Some(Ok(m)), Some(_)) => m.needs(),
                _ => 0,
            };
            let k = match srcs
                .iter()
                .position(|s| s.message == mi && s.mux == sig.mux)
            {
                Some(k) => k,
                None => {
                    srcs.push(Src {
                        message: mi,
                        mux: sig.mux,
                        signals: Vec::new(),
                        needs: mux_needs,
                        label: match sig.mux {
                            Some(v) => format!("message {} (multiplexor {v})", msg.label()),
                            None => format!("message {}", msg.label()),
                        },
                    });
                    cols.push(Vec::new());
                    srcs.len() - 1
                }
            };
            if let (Some(s), Some(c)) = (srcs.get_mut(k), cols.get_mut(k)) {
                s.needs = s.needs.max(layout.needs());
                s.signals.push((layout, sig.factor, sig.offset));
                c.push(col);
            }
        }
        let mut by_id: HashMap<(u32, bool), Vec<usize>> = HashMap::new();
        for (k, s) in srcs.iter().enumerate() {
            if let Some(m) = db.messages.get(s.message) {
                by_id.entry((m.id, m.extended)).or_default().push(k);
            }
        }
        // Pre-scan: frames per source, first and last time, first appearance order.
        let mut scan = reader(log)?;
        let mut f = Frame::empty();
        // Per source: frames, first and last time, the scan's frame number of its first, and
        // its first intervals (the median is its period: a missed frame does not move it).
        let mut stats: Vec<(u64, f64, f64, u64)> =
            vec![(0, f64::NAN, f64::NAN, u64::MAX); srcs.len()];
        let mut intervals: Vec<Vec<f64>> = vec![Vec::new(); srcs.len()];
        let (mut n, mut t_first, mut ended) = (0u64, f64::NAN, false);
        let mut ids_seen: Vec<u32> = Vec::new();
        loop {
            if !scan.next_frame(&mut f)? {
                ended = true;
                break;
            }
            if options.bus.is_some_and(|b| f.bus != b) {
                continue;
            }
            n += 1;
            if t_first.is_nan() {
                t_first = f.t;
            }
            if n > SCAN_FRAMES || f.t - t_first > SCAN_SECONDS {
                break;
            }
            if ids_seen.len() < 16 && !ids_seen.contains(&f.id) {
                ids_seen.push(f.id);
            }
            for &k in by_id
                .get(&(f.id, f.extended))
                .map(Vec::as_slice)
                .unwrap_or_default()
            {
                let (Some(s), Some(st)) = (srcs.get(k), stats.get_mut(k)) else {
                    continue;
                };
                if !mux_matches(&db, s, f.payload()) {
                    continue;
                }
                st.0 += 1;
                if st.1.is_nan() {
                    st.1 = f.t;
                    st.3 = n;
                } else if let Some(iv) = intervals.get_mut(k)
                    && iv.len() < 10_000
                {
                    iv.push(f.t - st.2);
                }
                st.2 = f.t;
            }
        }
        let bytes_scanned = scan.bytes_read();
        drop(scan);
        if n > 0 && stats.iter().all(|s| s.0 == 0) && !srcs.is_empty() {
            let wanted: Vec<String> = srcs.iter().map(|s| s.label.clone()).collect();
            let seen: Vec<String> = ids_seen.iter().map(|i| format!("{i:#x}")).collect();
            return Err(LogError::Mismatch {
                path: log.to_path_buf(),
                dbc: dbc.to_path_buf(),
                reason: format!(
                    "none of its {} frames in the first {SCAN_SECONDS} s is of the {} (ids seen: {})",
                    n.min(SCAN_FRAMES),
                    wanted.join(", "),
                    seen.join(", ")
                ),
            });
        }
        let periods: Vec<Option<f64>> = intervals
            .iter_mut()
            .map(|iv| {
                iv.sort_by(f64::total_cmp);
                iv.get(iv.len() / 2).copied().filter(|p| *p > 0.0)
            })
            .collect();
        // The clock.
        let base = match &options.clock {
            Some(name) => srcs
                .iter()
                .position(|s| db.messages.get(s.message).is_some_and(|m| &m.name == name))
                .ok_or_else(|| {
                    channel_error(
                        dbc,
                        name,
                        format!(
                            "[can] clock: no mapped signal is in a message of this name (messages with mapped signals: {})",
                            srcs.iter().map(|s| s.label.clone()).collect::<Vec<_>>().join(", ")
                        ),
                    )
                })?,
            None => {
                let mut best: Option<usize> = None;
                for k in 0..srcs.len() {
                    let (Some(p), Some(st)) = (periods.get(k).copied().flatten(), stats.get(k))
                    else {
                        continue;
                    };
                    best = match best {
                        None => Some(k),
                        Some(b) => {
                            let pb = periods.get(b).copied().flatten().unwrap_or(f64::INFINITY);
                            let first_b = stats.get(b).map_or(0, |s| s.3);
                            if p * TIE < pb || (p < pb * TIE && st.3 > first_b) {
                                Some(k)
                            } else {
                                Some(b)
                            }
                        }
                    };
                }
                best.or_else(|| (0..srcs.len()).find(|&k| stats.get(k).is_some_and(|s| s.0 > 0)))
                    .unwrap_or(0)
            }
        };
        let clock = srcs.get(base).map(|s| s.label.clone()).unwrap_or_default();
        let rows_hint = stats.get(base).map(|s| {
            if ended || bytes_scanned == 0 {
                s.0
            } else {
                let size = std::fs::metadata(log).map_or(0, |m| m.len());
                (s.0 as f64 * size as f64 / bytes_scanned as f64) as u64
            }
        });
        let mut columns = Vec::with_capacity(channels.len() + 1);
        columns.push(time.to_string());
        columns.extend(channels.iter().map(|c| c.to_string()));
        let aligner = Aligner::new(channels.len(), cols, periods, base);
        let seen = vec![false; srcs.len()];
        Ok(CanSource {
            log: log.to_path_buf(),
            dbc: dbc.to_path_buf(),
            reader: reader(log)?,
            options: options.clone(),
            columns,
            db,
            by_id,
            srcs,
            seen,
            aligner,
            clock,
            frame: Frame::empty(),
            values: Vec::new(),
            last_t: f64::NEG_INFINITY,
            done: false,
            rows_hint,
        })
    }

    /// What clocks the rows: "message IMU (0x101)".
    pub fn clock(&self) -> &str {
        &self.clock
    }

    /// Decodes the current frame into the aligner.
    fn take_frame(&mut self) -> Result<(), LogError> {
        let f = &self.frame;
        let Some(ks) = self.by_id.get(&(f.id, f.extended)) else {
            return Ok(());
        };
        let t = if f.t < self.last_t {
            if f.t < self.last_t - BACKWARDS_TOLERANCE {
                return Err(LogError::Malformed {
                    path: self.log.clone(),
                    reason: format!(
                        "{}: time goes back from {} s to {} s",
                        self.reader.position(),
                        self.last_t,
                        f.t
                    ),
                });
            }
            self.last_t
        } else {
            f.t
        };
        self.last_t = t;
        let payload = f.payload();
        for &k in ks {
            let Some(s) = self.srcs.get(k) else {
                continue;
            };
            if !mux_matches(&self.db, s, payload) {
                continue;
            }
            if payload.len() < s.needs {
                let size = self.db.messages.get(s.message).map_or(0, |m| m.size);
                return Err(LogError::Mismatch {
                    path: self.log.clone(),
                    dbc: self.dbc.clone(),
                    reason: format!(
                        "{}: a frame of {} has {} data bytes; its signals need {} ({} bytes in the DBC)",
                        self.reader.position(),
                        s.label,
                        payload.len(),
                        s.needs,
                        size
                    ),
                });
            }
            self.values.clear();
            self.values.extend(
                s.signals
                    .iter()
                    .map(|(l, factor, offset)| {
                        l.raw(payload).map_or(f64::NAN, |r| r * factor + offset)
                    })
                    .map(|v| if v.is_finite() { v } else { f64::NAN }),
            );
            if let Some(seen) = self.seen.get_mut(k) {
                *seen = true;
            }
            self.aligner.push(k, t, &self.values);
        }
        Ok(())
    }
}

/// The frame's multiplexor selects source `s` (always, for a source of plain signals).
fn mux_matches(db: &Database, s: &Src, payload: &[u8]) -> bool {
    let Some(want) = s.mux else {
        return true;
    };
    let msg: Option<&MessageDef> = db.messages.get(s.message);
    match msg.and_then(|m| m.mux.as_ref()) {
        Some(Ok(l)) => l.raw_unsigned(payload) == Some(want),
        _ => false,
    }
}

impl RowSource for CanSource {
    fn columns(&self) -> &[String] {
        &self.columns
    }

    fn next_row(&mut self, row: &mut [f64]) -> Result<bool, LogError> {
        loop {
            let clock = &self.clock;
            let log = &self.log;
            if self.aligner.pop(row).map_err(|why| LogError::Malformed {
                path: log.clone(),
                reason: format!("{clock}: {why}"),
            })? {
                return Ok(true);
            }
            if self.done {
                return Ok(false);
            }
            if !self.reader.next_frame(&mut self.frame)? {
                // A mapped message that never came: the DBC (or the map) does not fit the log.
                if let Some(k) = self.seen.iter().position(|s| !s) {
                    let label = self
                        .srcs
                        .get(k)
                        .map(|s| s.label.clone())
                        .unwrap_or_default();
                    return Err(LogError::Mismatch {
                        path: self.log.clone(),
                        dbc: self.dbc.clone(),
                        reason: format!(
                            "no frame of {label} in the whole log{}",
                            self.options
                                .bus
                                .map(|b| format!(" on bus {b}"))
                                .unwrap_or_default()
                        ),
                    });
                }
                self.aligner.finish();
                self.done = true;
                continue;
            }
            if self.options.bus.is_some_and(|b| self.frame.bus != b) {
                continue;
            }
            self.take_frame()?;
        }
    }

    fn rows_hint(&self) -> Option<u64> {
        self.rows_hint
    }

    fn path(&self) -> &Path {
        &self.log
    }

    fn alignment(&self) -> Option<Alignment> {
        Some(Alignment::of(&self.aligner, &self.columns, &self.clock))
    }
}

#[cfg(test)]
mod tests {
    use super::super::blf::BlfWriter;
    use super::*;
    use std::io::Cursor;

    const DBC: &str = r#"VERSION ""
NS_ :
BS_:
BU_: ECU
BO_ 257 IMU: 8 ECU
 SG_ LongAccel : 0|16@1- (0.001,0) [-32|32] "m/s2" Vector__XXX
 SG_ YawRate : 23|16@0- (0.0001,0) [-3|3] "rad/s" Vector__XXX
BO_ 258 Wheels: 8 ECU
 SG_ Mux M : 0|2@1+ (1,0) [0|3] "" Vector__XXX
 SG_ Front m0 : 8|16@1+ (0.01,-10) [0|600] "rad/s" Vector__XXX
 SG_ Rear m1 : 8|16@1+ (0.01,-10) [0|600] "rad/s" Vector__XXX
BO_ 2566914305 Speed: 8 ECU
 SG_ Vx : 0|64@1- (1,0) [0|0] "m/s" Vector__XXX
SIG_VALTYPE_ 2566914305 Vx : 2;
"#;

    /// 100 cycles of 1 ms: Speed at t, IMU at t + 0.1 ms (none at cycle 50), Wheels front at
    /// t + 0.2 ms and rear at t + 0.3 ms (none at cycle 70).
    fn log() -> Vec<u8> {
        let mut w = BlfWriter::new(Vec::new()).unwrap();
        for k in 0..100u32 {
            let t = f64::from(k) * 1e-3;
            w.frame(t, 0x1900_0101, true, 1, &(f64::from(k) * 0.5).to_le_bytes())
                .unwrap();
            if k != 50 {
                let ax = (k as i16 * 10 - 500).to_le_bytes();
                let yaw = (-(k as i16)).to_be_bytes();
                w.frame(
                    t + 1e-4,
                    0x101,
                    false,
                    1,
                    &[ax[0], ax[1], yaw[0], yaw[1], 0, 0, 0, 0],
                )
                .unwrap();
            }
            let raw = (k as u16 + 1000).to_le_bytes();
            w.frame(t + 2e-4, 0x102, false, 1, &[0, raw[0], raw[1]])
                .unwrap();
            if k != 70 {
                w.frame(t + 3e-4, 0x102, false, 1, &[1, raw[0], raw[1]])
                    .unwrap();
            }
        }
        w.finish().unwrap()
    }

    fn source(
        bytes: Vec<u8>,
        dbc: &str,
        channels: &[&str],
        opts: &CanOptions,
    ) -> Result<CanSource, LogError> {
        let db = Database::parse(dbc.as_bytes(), Path::new("car.dbc"))?;
        let open = move |p: &Path| -> Result<Box<dyn FrameReader>, LogError> {
            Ok(Box::new(BlfReader::from_reader(
                Cursor::new(bytes.clone()),
                p,
            )?))
        };
        CanSource::with_database(
            Path::new("drive.blf"),
            Path::new("car.dbc"),
            db,
            open,
            opts,
            "t",
            channels,
        )
    }

    fn rows(src: &mut CanSource) -> Vec<Vec<f64>> {
        let mut out = Vec::new();
        let mut r = vec![0.0; src.columns().len()];
        while src.next_row(&mut r).unwrap() {
            out.push(r.clone());
        }
        out
    }

    #[test]
    fn messages_at_one_rate_give_rows_on_the_last_of_the_cycle_with_gaps_flagged() {
        let channels = ["IMU.LongAccel", "YawRate", "Front", "Rear", "Speed.Vx"];
        let mut src = source(log(), DBC, &channels, &CanOptions::default()).unwrap();
        // All at 1 ms: the clock is the last in the cycle, the rear wheels (multiplexor 1).
        assert_eq!(src.clock(), "message Wheels (0x102) (multiplexor 1)");
        assert_eq!(src.rows_hint(), Some(99));
        let got = rows(&mut src);
        assert_eq!(got.len(), 100);
        for (k, r) in got.iter().enumerate() {
            let kf = k as f64;
            assert!((r[0] - (kf * 1e-3 + 3e-4)).abs() < 1e-9, "row {k}: {r:?}");
            let j = if k == 50 { 49.0 } else { kf };
            assert!(
                (r[1] - (j * 10.0 - 500.0) * 0.001).abs() < 1e-12,
                "row {k}: {r:?}"
            );
            assert!((r[2] - (-j * 1e-4)).abs() < 1e-12, "row {k}: {r:?}");
            assert!(
                (r[3] - ((kf + 1000.0) * 0.01 - 10.0)).abs() < 1e-9,
                "row {k}: {r:?}"
            );
            if k == 70 {
                assert!(r[4].is_nan(), "row {k}: {r:?}");
            } else {
                assert!(
                    (r[4] - ((kf + 1000.0) * 0.01 - 10.0)).abs() < 1e-9,
                    "row {k}: {r:?}"
                );
            }
            assert_eq!(r[5], kf * 0.5, "row {k}");
        }
        let a = src.alignment().unwrap();
        assert_eq!(a.gap_rows, 1);
        // The missing IMU frame of cycle 50: its cycle-49 values held once.
        assert_eq!(
            a.held,
            [("IMU.LongAccel".to_string(), 1), ("YawRate".to_string(), 1)]
        );
    }

    #[test]
    fn a_named_clock_an_absent_signal_and_a_dbc_that_does_not_match_are_named() {
        let opts = CanOptions {
            bus: None,
            clock: Some("Speed".into()),
        };
        let mut src = source(log(), DBC, &["Vx", "Rear"], &opts).unwrap();
        assert_eq!(src.clock(), "message Speed (0x19000101, extended)");
        let got = rows(&mut src);
        assert_eq!(got.len(), 100);
        // Rows at the Speed frames: the rear wheels of the cycle before.
        assert!(
            got[0][2].is_nan() && got[1][2].abs() < 1e-9,
            "{:?}",
            &got[..2]
        );

        let e = source(log(), DBC, &["IMU.Pitch"], &CanOptions::default())
            .err()
            .unwrap();
        assert!(
            matches!(&e, LogError::MissingChannel { path, channel, present }
                if path == Path::new("car.dbc") && channel == "IMU.Pitch" && present.contains("IMU.YawRate")),
            "{e}"
        );
        // A DBC whose messages are not on the bus.
        let other = DBC.replace("BO_ 257 IMU", "BO_ 1000 IMU");
        let e = source(log(), &other, &["LongAccel"], &CanOptions::default())
            .err()
            .unwrap();
        let text = e.to_string();
        assert!(
            text.starts_with("drive.blf: does not match car.dbc: none of its 398 frames"),
            "{text}"
        );
        assert!(text.contains("0x101"), "{text}");
        // A DBC whose message is longer than the frames.
        let long = DBC
            .replace(" SG_ Vx : 0|64@1-", " SG_ Vx : 64|64@1-")
            .replace("Speed: 8", "Speed: 16");
        let mut src = source(log(), &long, &["Vx"], &CanOptions::default()).unwrap();
        let mut r = [0.0; 2];
        let e = src.next_row(&mut r).unwrap_err().to_string();
        assert!(e.contains("has 8 data bytes; its signals need 16"), "{e}");
    }
}
