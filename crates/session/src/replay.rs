//! Replay of a recording folder (`spec/channels.md`): its logs, in any format of
//! [`wheeldiag_logs`], streamed and merged by time into the sample order of a live run (at one
//! instant the vehicle sample first, then the motors in wheel order), with the channel map and
//! unit scales of `meta.toml` and `--map` applied. Gaps and missing samples reach the diagnoser
//! as missing (`NaN`) samples at the log's nominal rate, never interpolated; time that does not
//! increase is an error naming the file and row.
//!
//! Threads: each log is read on its own thread, and each motor log's samples go through that
//! motor's [`MotorLane`] there (the low level, its trace); the merge on the caller's thread
//! sees the vehicle rows and only what the lanes return, in the same time order.

use crate::record::{MOTOR_COLUMNS, VEHICLE_COLUMNS};
use crate::{Error, ErrorKind, MapProblem, Result, RowProblem};
use std::collections::{BTreeMap, VecDeque};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use wheeldiag_core::math::angle::wrap_2pi;
use wheeldiag_core::{MotorId, MotorSample, VehicleSample, Wheel};
use wheeldiag_logs::can::CanOptions;
use wheeldiag_logs::{self as log, Alignment, Format, LogError, RowSource};
use wheeldiag_sim::scenario::{
    CanSpec, ChannelSource, Meta, ParkConvention, ScenarioKind, parse_meta,
};

/// A gap longer than this many nominal periods is filled with missing samples.
const GAP_PERIODS: f64 = 1.5;
/// At most this many missing samples are inserted for one gap (a longer one is an error: the
/// log does not belong together).
const MAX_GAP_SAMPLES: u64 = 10_000_000;

/// A recording folder, opened.
pub struct Recording {
    /// The folder.
    pub dir: PathBuf,
    /// `meta.toml`.
    pub meta: Meta,
    /// The vehicle log (vehicle recordings).
    pub vehicle: Option<VehicleLog>,
    /// The channel map of the vehicle log: `[channels]` (or `[can.channels]` for a CAN log)
    /// and `--map`.
    pub vehicle_channels: BTreeMap<String, ChannelSource>,
    /// Motor logs, in wheel order.
    pub motors: Vec<MotorLog>,
}

/// Where a recording's vehicle channels come from.
#[derive(Clone, Debug, PartialEq)]
pub enum VehicleLog {
    /// A log file: `vehicle.{csv,parquet,mf4}`.
    File(PathBuf),
    /// A CAN log decoded with a DBC file (`[can]` in `meta.toml`,
    /// `docs/extensions/channels.md`).
    Can {
        /// The CAN log (`.blf`, `.asc`, candump `.log`).
        log: PathBuf,
        /// The DBC file.
        dbc: PathBuf,
        /// Bus, message choice.
        options: CanOptions,
    },
}

impl VehicleLog {
    /// The file the samples are read from.
    pub fn path(&self) -> &Path {
        match self {
            VehicleLog::File(p) | VehicleLog::Can { log: p, .. } => p,
        }
    }
}

/// One motor's log.
#[derive(Clone, Debug, PartialEq)]
pub struct MotorLog {
    /// Which motor.
    pub motor: MotorId,
    /// The file: `motor_W.EXT`, or the vehicle's MDF4 file when that holds the motor's channels.
    pub path: PathBuf,
    /// The names (channel-map keys) of our motor channels in that file, `t` first: those of
    /// [`MOTOR_COLUMNS`] in a motor log; `ia_fl`, `ib_fl`, ... in a vehicle file
    /// ([`combined_motor_keys`]).
    pub keys: Vec<String>,
}

/// The channel names of motor `wheel` in a vehicle file that holds the motors too: our motor
/// channel with the wheel's suffix, as the vehicle log names its wheel channels (`omega_fl`):
/// `t`, `ia_fl`, `ib_fl`, `theta_fl`, `omega_r_fl`, `vd_fl`, `vq_fl`.
pub fn combined_motor_keys(wheel: Wheel) -> Vec<String> {
    MOTOR_COLUMNS
        .iter()
        .map(|c| {
            if *c == "t" {
                "t".to_string()
            } else {
                format!("{c}_{wheel}")
            }
        })
        .collect()
}

fn find_log(dir: &Path, stem: &str) -> Option<PathBuf> {
    Format::ALL
        .iter()
        .map(|f| dir.join(format!("{stem}.{}", f.extension())))
        .find(|p| p.is_file())
}

/// Parses `--map OURS=THEIRS[*SCALE]` entries.
pub fn parse_map(entries: &[String]) -> Result<BTreeMap<String, ChannelSource>> {
    let mut map = BTreeMap::new();
    for e in entries {
        let bad = |problem| ErrorKind::Map {
            entry: e.clone(),
            problem,
        };
        let (ours, theirs) = e.split_once('=').ok_or_else(|| bad(MapProblem::Syntax))?;
        let (name, scale) = match theirs.rsplit_once('*') {
            Some((n, s)) => (
                n,
                s.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite() && *x != 0.0)
                    .ok_or_else(|| bad(MapProblem::Scale(s.to_string())))?,
            ),
            None => (theirs, 1.0),
        };
        let known = VEHICLE_COLUMNS
            .iter()
            .chain(MOTOR_COLUMNS.iter())
            .any(|c| *c == ours.trim())
            || Wheel::ALL
                .iter()
                .any(|w| combined_motor_keys(*w).iter().any(|k| k == ours.trim()));
        if !known {
            return Err(bad(MapProblem::UnknownChannel(ours.to_string())).into());
        }
        map.insert(
            ours.trim().to_string(),
            ChannelSource {
                name: name.trim().to_string(),
                scale,
                offset: 0.0,
            },
        );
    }
    Ok(map)
}

impl Recording {
    /// Opens the folder `dir`; `map` (from `--map`) overrides `meta.toml`'s `[channels]` (and
    /// `[can.channels]`).
    pub fn open(dir: &Path, map: BTreeMap<String, ChannelSource>) -> Result<Self> {
        let meta_path = dir.join("meta.toml");
        let text = crate::simulate::read_text(&meta_path)?;
        let mut meta = parse_meta(&text).map_err(|error| ErrorKind::Scenario {
            origin: meta_path.display().to_string(),
            error,
        })?;
        meta.channels.extend(map.clone());
        let (vehicle, vehicle_channels) = match &meta.can {
            Some(can) => {
                let (log, options) = can_log(dir, &meta_path, can)?;
                let mut channels = can.channels.clone();
                channels.extend(map);
                let dbc = dir.join(&can.dbc);
                (Some(VehicleLog::Can { log, dbc, options }), channels)
            }
            None => (
                find_log(dir, "vehicle").map(VehicleLog::File),
                meta.channels.clone(),
            ),
        };
        let motor_log = |motor: MotorId, stem: String| {
            find_log(dir, &stem).map(|path| MotorLog {
                motor,
                path,
                keys: MOTOR_COLUMNS.iter().map(|c| c.to_string()).collect(),
            })
        };
        let motors: Vec<MotorLog> = match meta.kind {
            ScenarioKind::Vehicle => {
                // A motor without its own log may be in the vehicle's MDF4 file.
                let combined = match &vehicle {
                    Some(VehicleLog::File(p)) if Format::of(p) == Some(Format::Mf4) => {
                        Some((p.clone(), log::channel_names(p)?))
                    }
                    _ => None,
                };
                Wheel::ALL
                    .iter()
                    .filter_map(|w| {
                        let id = MotorId::Wheel(*w);
                        motor_log(id, format!("motor_{w}")).or_else(|| {
                            let (path, names) = combined.as_ref()?;
                            let keys = combined_motor_keys(*w);
                            let ia = keys.get(1)?;
                            let name = meta.channels.get(ia).map_or(ia.as_str(), |c| &c.name);
                            names.iter().any(|n| n == name).then(|| MotorLog {
                                motor: id,
                                path: path.clone(),
                                keys,
                            })
                        })
                    })
                    .collect()
            }
            ScenarioKind::MotorBench => motor_log(MotorId::Bench, "motor_bench".into())
                .into_iter()
                .collect(),
        };
        match meta.kind {
            ScenarioKind::Vehicle if vehicle.is_none() => {
                return Err(ErrorKind::NoVehicleLog(dir.to_path_buf()).into());
            }
            ScenarioKind::MotorBench if motors.is_empty() => {
                return Err(ErrorKind::NoMotorLog(dir.to_path_buf()).into());
            }
            _ => {}
        }
        Ok(Recording {
            dir: dir.to_path_buf(),
            meta,
            vehicle,
            vehicle_channels,
            motors,
        })
    }
}

/// The CAN log of `[can]`: the one named, or the folder's only `.blf`, `.asc` or `.log` file.
fn can_log(dir: &Path, meta_path: &Path, can: &CanSpec) -> Result<(PathBuf, CanOptions)> {
    let bad = |message: String| ErrorKind::Can {
        meta: meta_path.to_path_buf(),
        message,
    };
    for key in can.channels.keys() {
        if !VEHICLE_COLUMNS.iter().skip(1).any(|c| c == key) {
            return Err(bad(format!(
                "[can.channels] `{key}` is not a vehicle channel of spec/channels.md (CAN logs carry the vehicle channels)"
            ))
            .into());
        }
    }
    let log = match &can.log {
        Some(name) => dir.join(name),
        None => {
            let found: Vec<PathBuf> = std::fs::read_dir(dir)
                .map_err(|source| ErrorKind::File {
                    action: "read",
                    path: dir.to_path_buf(),
                    source,
                })?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_file() && wheeldiag_logs::can::LogFormat::of(p).is_some())
                .collect();
            match found.as_slice() {
                [one] => one.clone(),
                [] => {
                    return Err(bad(format!(
                        "[can] names no `log`, and {} holds no .blf, .asc or .log file",
                        dir.display()
                    ))
                    .into());
                }
                many => {
                    let names: Vec<String> = many
                        .iter()
                        .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
                        .collect();
                    return Err(bad(format!(
                        "[can] names no `log`, and {} holds several CAN logs ({}): name one",
                        dir.display(),
                        names.join(", ")
                    ))
                    .into());
                }
            }
        }
    };
    let options = CanOptions {
        bus: can.bus,
        clock: can.clock.clone(),
    };
    Ok((log, options))
}

/// Our channels of one row of a log with `N` channels (15 vehicle, 7 motor), index 0 = `t`.
type Row<const N: usize> = [f64; N];

/// One log mapped onto our channels, checked row by row.
struct MappedLog<const N: usize> {
    src: Box<dyn RowSource>,
    /// For each of our channels: (column in the log, scale, offset).
    map: Vec<(usize, f64, f64)>,
    raw: Vec<f64>,
    row: u64,
    last_t: f64,
    dt: Option<f64>,
    /// Missing samples still to emit before `pending`.
    gap_left: u64,
    pending: Option<Row<N>>,
    /// Flagged samples: rows with a missing (NaN) value, and inserted gap samples.
    pub flagged: u64,
}

impl<const N: usize> MappedLog<N> {
    /// Opens `log` for our channels `keys` (`N` of them, the time first), each through the
    /// channel map `channels` (our name → the log's, scale, offset).
    fn open(
        log: &VehicleLog,
        keys: &[String],
        channels: &BTreeMap<String, ChannelSource>,
        dt: Option<f64>,
    ) -> Result<Self, LogError> {
        let mut names = Vec::with_capacity(keys.len());
        let mut map = Vec::with_capacity(keys.len());
        for (i, key) in keys.iter().enumerate() {
            let (theirs, scale, offset) = match channels.get(key) {
                Some(c) => (c.name.as_str(), c.scale, c.offset),
                None => (key.as_str(), 1.0, 0.0),
            };
            names.push(theirs);
            map.push((i, scale, offset));
        }
        let (time, rest) = names.split_first().unwrap_or((&"t", &[]));
        let opened = match log {
            VehicleLog::File(path) => log::open_channels(path, time, rest),
            VehicleLog::Can { log, dbc, options } => {
                wheeldiag_logs::can::open(log, dbc, options, time, rest)
            }
        };
        // A channel missing under a mapped name says which of ours it stands for.
        let src = opened.map_err(|e| match e {
            LogError::MissingChannel {
                path,
                channel,
                present,
            } => {
                let ours = names
                    .iter()
                    .zip(keys)
                    .find(|(n, k)| **n == channel && **k != channel)
                    .map(|(_, k)| k.clone());
                LogError::MissingChannel {
                    path,
                    channel: match ours {
                        Some(k) => format!("{channel} (for {k})"),
                        None => channel,
                    },
                    present,
                }
            }
            other => other,
        })?;
        let raw = vec![f64::NAN; src.columns().len()];
        Ok(MappedLog {
            src,
            map,
            raw,
            row: 0,
            last_t: f64::NEG_INFINITY,
            dt,
            gap_left: 0,
            pending: None,
            flagged: 0,
        })
    }

    /// The next row in our channel order (index 0 is `t`); `None` at the end.
    fn next(&mut self) -> Result<Option<Row<N>>> {
        if self.gap_left > 0 {
            self.gap_left -= 1;
            self.flagged += 1;
            let t = self.last_t + self.dt.unwrap_or(0.0);
            self.last_t = t;
            let mut out = [f64::NAN; N];
            if let Some(t0) = out.first_mut() {
                *t0 = t;
            }
            return Ok(Some(out));
        }
        if let Some(p) = self.pending.take() {
            self.last_t = p[0];
            return Ok(Some(p));
        }
        if !self.src.next_row(&mut self.raw)? {
            return Ok(None);
        }
        self.row += 1;
        let mut out = [f64::NAN; N];
        let mut missing = false;
        for (slot, &(i, scale, offset)) in out.iter_mut().zip(&self.map) {
            *slot = self.raw.get(i).map_or(f64::NAN, |v| v * scale + offset);
            missing |= slot.is_nan();
        }
        let t = out.first().copied().unwrap_or(f64::NAN);
        let bad = |problem| ErrorKind::Row {
            path: self.src.path().to_path_buf(),
            row: self.row,
            problem,
        };
        if !t.is_finite() {
            return Err(bad(RowProblem::NoTime).into());
        }
        if t <= self.last_t {
            return Err(bad(RowProblem::Backwards {
                from: self.last_t,
                to: t,
            })
            .into());
        }
        if missing {
            self.flagged += 1;
        }
        match self.dt {
            None if self.last_t.is_finite() => self.dt = Some(t - self.last_t),
            Some(dt) if self.last_t.is_finite() && t - self.last_t > GAP_PERIODS * dt => {
                let gap = ((t - self.last_t) / dt).round() as u64 - 1;
                if gap > MAX_GAP_SAMPLES {
                    return Err(bad(RowProblem::Gap(t - self.last_t)).into());
                }
                if gap > 0 {
                    self.gap_left = gap;
                    self.pending = Some(out);
                    return self.next();
                }
            }
            _ => {}
        }
        self.last_t = t;
        Ok(Some(out))
    }
}

/// Work done on a motor log's own reader thread, sample by sample in time order (the low
/// level of that motor, its traces), so that the motors' share of a replay runs in parallel.
/// What it returns for a sample goes through the merge to the [`SampleSink`].
pub trait MotorLane: Send {
    /// What the sink must see of a sample.
    type Item: Send;
    /// Processes one sample (missing channels are `NaN`); `Some` if the sink must see it.
    fn sample(&mut self, s: &MotorSample) -> Result<Option<Self::Item>>;
}

/// Receives the merged stream of a replay in live order: at one instant the vehicle sample
/// first, then the motors' items in wheel order.
pub trait SampleSink<I> {
    /// A vehicle sample.
    fn vehicle(&mut self, s: &VehicleSample) -> Result<()>;
    /// What `motor`'s lane returned for its sample at time `t` (s).
    fn motor(&mut self, motor: MotorId, t: f64, item: I) -> Result<()>;
}

/// What a replay read.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReplaySummary {
    /// Vehicle samples fed (including inserted missing ones).
    pub vehicle_samples: u64,
    /// Motor samples fed, all motors.
    pub motor_samples: u64,
    /// Samples flagged as missing or with missing channels.
    pub flagged: u64,
    /// Channels of a log at a lower rate than its clock (a multi-group MDF4 file, a CAN log),
    /// by their names in the log, with the samples in which each held its last value
    /// (`docs/extensions/channels.md`, "Channels at different rates").
    pub held: Vec<(String, u64)>,
    /// What clocked the samples of each log whose channels came at several rates (a channel
    /// group, a CAN message).
    pub clocks: Vec<String>,
    /// Time of the last sample plus one period, s.
    pub duration: f64,
}

/// Estimated number of rows of the recording's logs: (vehicle, per motor).
pub fn rows_hint(rec: &Recording) -> Result<(u64, u64)> {
    let v = match &rec.vehicle {
        Some(VehicleLog::File(p)) => log::open(p)?.rows_hint().unwrap_or(0),
        Some(can @ VehicleLog::Can { .. }) => {
            let keys: Vec<String> = VEHICLE_COLUMNS.iter().map(|c| c.to_string()).collect();
            MappedLog::<15>::open(can, &keys, &rec.vehicle_channels, None)?
                .src
                .rows_hint()
                .unwrap_or(0)
        }
        None => 0,
    };
    let m = match rec.motors.first() {
        Some(m) => MappedLog::<7>::open(
            &VehicleLog::File(m.path.clone()),
            &m.keys,
            &rec.meta.channels,
            None,
        )?
        .src
        .rows_hint()
        .unwrap_or(0),
        None => 0,
    };
    Ok((v, m))
}

/// Rows per batch handed from a log's reader thread to the merge (and rows a motor lane
/// reads before it hands over what it has, however little).
const BATCH_ROWS: usize = 2048;
/// Batches queued per log: with the one being filled, the one being merged and the recycled
/// ones, a log holds at most about `2 * QUEUE + 2` batches whatever its length.
const QUEUE: usize = 2;

/// What a log's reader thread knows at the end of the log.
#[derive(Clone)]
struct LogEnd {
    samples: u64,
    flagged: u64,
    last_t: f64,
    dt: Option<f64>,
    /// How the log's channels at different rates were put onto its clock, if they were.
    alignment: Option<Alignment>,
}

/// From a reader thread to the merge, in log order.
enum Msg<T> {
    Rows(Vec<T>),
    End(LogEnd),
    Failed(Error),
}

/// What a reader thread runs: a log, read row by row, and what is made of each row.
trait Producer: Send {
    /// What goes to the merge.
    type Item: Send;
    /// Reads one row and pushes what it gives onto `out`; `false` at the end of the log.
    fn step(&mut self, out: &mut Vec<Self::Item>) -> Result<bool>;
    /// The log's end state.
    fn end(&self) -> LogEnd;
}

fn log_end<const N: usize>(log: &MappedLog<N>, samples: u64) -> LogEnd {
    LogEnd {
        samples,
        flagged: log.flagged,
        last_t: log.last_t,
        dt: log.dt,
        alignment: log.src.alignment(),
    }
}

/// The vehicle log: every row goes to the merge.
struct VehicleRows {
    log: MappedLog<15>,
    samples: u64,
}

impl Producer for VehicleRows {
    type Item = Row<15>;

    fn step(&mut self, out: &mut Vec<Row<15>>) -> Result<bool> {
        match self.log.next()? {
            Some(r) => {
                out.push(r);
                self.samples += 1;
                Ok(true)
            }
            None => Ok(false),
        }
    }

    fn end(&self) -> LogEnd {
        log_end(&self.log, self.samples)
    }
}

/// A motor log: each row as a [`MotorSample`] (with the recording's voltage delay and Park
/// convention applied) through the motor's lane.
struct MotorRows<L> {
    log: MappedLog<7>,
    lane: L,
    delay: usize,
    voltages: VecDeque<(f64, f64)>,
    park_shift: f64,
    samples: u64,
}

impl<L: MotorLane> Producer for MotorRows<L> {
    type Item = (f64, L::Item);

    fn step(&mut self, out: &mut Vec<(f64, L::Item)>) -> Result<bool> {
        let Some(r) = self.log.next()? else {
            return Ok(false);
        };
        self.samples += 1;
        // Voltage delay: a drive that applies (vd, vq) `delay` samples after its row means the
        // voltage acting from row k's time is the one logged `delay` rows earlier.
        let (vd, vq) = if self.delay == 0 {
            (r[5], r[6])
        } else {
            let q = &mut self.voltages;
            q.push_back((r[5], r[6]));
            if q.len() > self.delay {
                q.pop_front().unwrap_or((f64::NAN, f64::NAN))
            } else {
                (f64::NAN, f64::NAN)
            }
        };
        let s = MotorSample {
            t: r[0],
            ia: r[1],
            ib: r[2],
            theta: if self.park_shift == 0.0 {
                r[3]
            } else {
                wrap_2pi(r[3] + self.park_shift)
            },
            omega_r: r[4],
            vd,
            vq,
        };
        if let Some(item) = self.lane.sample(&s)? {
            out.push((s.t, item));
        }
        Ok(true)
    }

    fn end(&self) -> LogEnd {
        log_end(&self.log, self.samples)
    }
}

/// Runs `p` to the end of its log (its reader thread): batches go out on `tx`, drained ones
/// come back on `back` to be refilled; the first error ends the log. Stops early if the merge
/// has stopped listening. Returns the producer (a motor lane's results live in it).
fn pump<P: Producer>(mut p: P, tx: SyncSender<Msg<P::Item>>, back: Receiver<Vec<P::Item>>) -> P {
    loop {
        let mut batch = back
            .try_recv()
            .unwrap_or_else(|_| Vec::with_capacity(BATCH_ROWS));
        batch.clear();
        let mut failed = None;
        let mut rows = 0;
        let mut more = true;
        while rows < BATCH_ROWS && batch.len() < BATCH_ROWS {
            match p.step(&mut batch) {
                Ok(true) => rows += 1,
                Ok(false) => {
                    more = false;
                    break;
                }
                Err(e) => {
                    failed = Some(e);
                    break;
                }
            }
        }
        if !batch.is_empty() && tx.send(Msg::Rows(batch)).is_err() {
            return p;
        }
        let last = match failed {
            Some(e) => Msg::Failed(e),
            None if more => continue,
            None => Msg::End(p.end()),
        };
        let _ = tx.send(last);
        return p;
    }
}

/// The merge's end of one log read on its own thread: its items in order, then its end.
struct Stream<T> {
    rx: Receiver<Msg<T>>,
    back: SyncSender<Vec<T>>,
    batch: VecDeque<T>,
    end: Option<LogEnd>,
}

impl<T: Send> Stream<T> {
    /// Starts `p` on a thread of `scope`; the thread's result is the producer.
    fn spawn<'s, P: Producer<Item = T> + 's>(
        scope: &'s std::thread::Scope<'s, '_>,
        p: P,
    ) -> (Self, std::thread::ScopedJoinHandle<'s, P>)
    where
        T: 's,
    {
        let (tx, rx) = sync_channel(QUEUE);
        let (back, back_rx) = sync_channel(QUEUE);
        let handle = scope.spawn(move || pump(p, tx, back_rx));
        let stream = Stream {
            rx,
            back,
            batch: VecDeque::new(),
            end: None,
        };
        (stream, handle)
    }

    /// The next item; `None` at the end (errors in log order, as the producer met them).
    fn next(&mut self) -> Result<Option<T>> {
        loop {
            if let Some(r) = self.batch.pop_front() {
                return Ok(Some(r));
            }
            if self.end.is_some() {
                return Ok(None);
            }
            let drained = Vec::from(std::mem::take(&mut self.batch));
            if drained.capacity() > 0 {
                // A full return queue just drops the batch.
                let _ = self.back.try_send(drained);
            }
            match self.rx.recv() {
                Ok(Msg::Rows(b)) => self.batch = VecDeque::from(b),
                Ok(Msg::End(e)) => self.end = Some(e),
                Ok(Msg::Failed(e)) => return Err(e),
                Err(_) => return Err(ErrorKind::ReaderStopped.into()),
            }
        }
    }
}

/// Streams the recording into `sink` in live order, each motor log's samples first through
/// its lane (`lanes`, one per [`Recording::motors`], in that order), on that log's own thread.
/// Each log is decoded on its own thread (they are independent until the merge by time), in
/// batches through bounded queues, so memory stays flat; what `sink` sees is the same as
/// reading the logs one row at a time. Returns the lanes with what they gathered.
pub fn replay<L: MotorLane>(
    rec: &Recording,
    lanes: Vec<L>,
    sink: &mut impl SampleSink<L::Item>,
) -> Result<(ReplaySummary, Vec<L>)> {
    if lanes.len() != rec.motors.len() {
        return Err(ErrorKind::Lanes {
            lanes: lanes.len(),
            logs: rec.motors.len(),
        }
        .into());
    }
    let channels = &rec.meta.channels;
    let rates = rec.meta.rates;
    let vehicle_keys: Vec<String> = VEHICLE_COLUMNS.iter().map(|c| c.to_string()).collect();
    let vehicle = match &rec.vehicle {
        Some(v) => Some(VehicleRows {
            log: MappedLog::open(
                v,
                &vehicle_keys,
                &rec.vehicle_channels,
                rates.map(|r| 1.0 / r.vehicle),
            )?,
            samples: 0,
        }),
        None => None,
    };
    // The vehicle samples of a CAN log come at its clock message's rate, which must be the
    // diagnoser's vehicle rate.
    if let Some(v) = &vehicle
        && let Some(a) = v.log.src.alignment()
        && let Some(period) = a.period
    {
        let rate = rates.unwrap_or_default().vehicle;
        if (period * rate - 1.0).abs() > 0.05 {
            return Err(ErrorKind::ClockRate {
                path: v.log.src.path().to_path_buf(),
                clock: a.clock,
                period,
                rate,
            }
            .into());
        }
    }
    let park_shift = match rec.meta.park {
        ParkConvention::QOnA => 0.0,
        ParkConvention::DOnA => core::f64::consts::FRAC_PI_2,
    };
    let motors = rec
        .motors
        .iter()
        .zip(lanes)
        .map(|(m, lane)| {
            Ok((
                m.motor,
                MotorRows {
                    log: MappedLog::open(
                        &VehicleLog::File(m.path.clone()),
                        &m.keys,
                        channels,
                        rates.map(|r| 1.0 / r.motor_control),
                    )?,
                    lane,
                    delay: rec.meta.voltage_delay_samples as usize,
                    voltages: Default::default(),
                    park_shift,
                    samples: 0,
                },
            ))
        })
        .collect::<Result<Vec<_>>>()?;
    std::thread::scope(|scope| {
        let vehicle = vehicle.map(|v| Stream::spawn(scope, v).0);
        let (streams, handles): (Vec<_>, Vec<_>) = motors
            .into_iter()
            .map(|(id, m)| {
                let (s, h) = Stream::spawn(scope, m);
                ((id, s), h)
            })
            .unzip();
        // `merge` owns the streams (the receiving ends) and drops them when it returns, so a
        // reader blocked on a full queue after an error stops before it is joined.
        let summary = merge(rec, vehicle, streams, sink);
        let lanes = handles
            .into_iter()
            .map(|h| {
                h.join()
                    .map(|m| m.lane)
                    .map_err(|_| Error::from(ErrorKind::ReaderPanicked))
            })
            .collect::<Result<Vec<_>>>();
        Ok((summary?, lanes?))
    })
}

/// The merge of [`replay`]: the streams' items by time into `sink`.
fn merge<I: Send>(
    rec: &Recording,
    mut vehicle: Option<Stream<Row<15>>>,
    mut motors: Vec<(MotorId, Stream<(f64, I)>)>,
    sink: &mut impl SampleSink<I>,
) -> Result<ReplaySummary> {
    let mut v_head = match vehicle.as_mut() {
        Some(v) => v.next()?,
        None => None,
    };
    let mut m_heads: Vec<Option<(f64, I)>> = Vec::with_capacity(motors.len());
    for (_, m) in motors.iter_mut() {
        m_heads.push(m.next()?);
    }
    let mut summary = ReplaySummary::default();
    loop {
        let next_motor = m_heads
            .iter()
            .enumerate()
            .filter_map(|(i, h)| h.as_ref().map(|r| (i, r.0)))
            .fold(None, |best: Option<(usize, f64)>, (i, t)| match best {
                Some((_, bt)) if bt <= t => best,
                _ => Some((i, t)),
            });
        let vehicle_first = match (&v_head, next_motor) {
            (Some(v), Some((_, tm))) => v[0] <= tm,
            (Some(_), None) => true,
            (None, Some(_)) => false,
            (None, None) => break,
        };
        if vehicle_first {
            let Some(r) = v_head.take() else { break };
            let s = VehicleSample {
                t: r[0],
                ax: r[1],
                ay: r[2],
                yaw_rate: r[3],
                vx: r[4],
                vx_gps: r[5],
                steer: r[6],
                omega: [r[7], r[8], r[9], r[10]],
                torque_cmd: [r[11], r[12], r[13], r[14]],
            };
            sink.vehicle(&s)?;
            v_head = match vehicle.as_mut() {
                Some(v) => v.next()?,
                None => None,
            };
        } else if let Some((i, _)) = next_motor {
            let Some((t, item)) = m_heads.get_mut(i).and_then(Option::take) else {
                break;
            };
            let Some((id, stream)) = motors.get_mut(i) else {
                break;
            };
            sink.motor(*id, t, item)?;
            if let Some(h) = m_heads.get_mut(i) {
                *h = stream.next()?;
            }
        }
    }
    fn end<T>(s: &Stream<T>) -> Option<LogEnd> {
        s.end.clone()
    }
    let ends: Vec<LogEnd> = vehicle
        .as_ref()
        .and_then(end)
        .into_iter()
        .chain(motors.iter().filter_map(|(_, m)| end(m)))
        .collect();
    summary.vehicle_samples = vehicle.as_ref().and_then(end).map_or(0, |e| e.samples);
    summary.motor_samples = motors
        .iter()
        .filter_map(|(_, m)| end(m))
        .map(|e| e.samples)
        .sum();
    summary.flagged = ends.iter().map(|e| e.flagged).sum();
    summary.held = ends
        .iter()
        .filter_map(|e| e.alignment.as_ref())
        .flat_map(|a| a.held.iter().cloned())
        .collect();
    summary.clocks = ends
        .iter()
        .filter_map(|e| e.alignment.as_ref().map(|a| a.clock.clone()))
        .collect();
    let last_t = ends
        .iter()
        .map(|e| e.last_t)
        .filter(|t| t.is_finite())
        .fold(0.0f64, f64::max);
    // The run lasted until one period after its last sample (of the vehicle log in a vehicle
    // recording, of the motor log on the bench), as `simulate` counts it.
    let main_log = match rec.meta.kind {
        ScenarioKind::Vehicle => vehicle.as_ref().and_then(end),
        ScenarioKind::MotorBench => motors.first().and_then(|(_, m)| end(m)),
    };
    summary.duration = match main_log {
        Some(m) if m.last_t.is_finite() => m.last_t + m.dt.unwrap_or(0.0),
        _ => last_t,
    };
    Ok(summary)
}
