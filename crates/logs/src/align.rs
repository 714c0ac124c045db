//! Signals at different rates onto one clock, as a replay of separate logs would see them
//! (`docs/extensions/channels.md`, "Channels at different rates"): updates of several sources
//! (the channel groups of an MDF4 file, the messages of a CAN log), each a time-ordered stream
//! of its own channels, become rows at the times of one source, the *base* (the fastest).
//!
//! - A row holds the base's values of that instant and, for every other source, its latest
//!   values at or before the row's time: held, never interpolated. A held value is counted
//!   ([`Aligner::held`]) the second time it goes into a row.
//! - A value older than 1.5 periods of its source is missing (`NaN`): the source's samples
//!   stopped.
//! - A base sample more than 1.5 base periods late is a gap: a row at the expected time
//!   (last row + one period) with the base's channels missing and the other sources' values
//!   of that time ([`Aligner::gap_rows`]). Updates that arrive after that time but before the
//!   gap is known are held back until it is, so that no row sees a value from its future.
//! - Updates at the same time as a base sample go into its row, whatever their order.
//!
//! Periods are the sources' nominal ones when the caller knows them (a CAN log's pre-scan),
//! else the interval between a source's first two updates, as the replay takes a log's rate.

use std::collections::VecDeque;

/// A sample this many periods late is missing.
pub(crate) const GAP_PERIODS: f64 = 1.5;
/// A gap of more missing samples of the clock than this is an error (a damaged time, or logs
/// that do not belong together): 1000 s at 1 kHz.
#[cfg(not(fuzzing))]
pub(crate) const MAX_GAP_ROWS: u64 = 1_000_000;
/// Under cargo-fuzz (`--cfg fuzzing`) the same paths with a smaller limit: most inputs the
/// fuzzer makes have a damaged time, and a million gap rows each kept the MDF4 and CAN targets
/// under 1,000 executions a second, nearly all of it in [`Aligner::emit`].
#[cfg(fuzzing)]
pub(crate) const MAX_GAP_ROWS: u64 = 1_000;

/// One source of updates.
struct Source {
    /// Output column (0-based, without the time column) of each of its values.
    cols: Vec<usize>,
    /// Time of its latest applied update (`-inf` before the first), and of the one before.
    t: f64,
    first_t: f64,
    /// Nominal period, s (given, or the interval between its first two updates).
    period: Option<f64>,
    /// Its latest values.
    values: Vec<f64>,
    /// Its latest values have gone into a row already.
    used: bool,
}

impl Source {
    fn apply(&mut self, t: f64, vals: &[f64]) {
        if self.period.is_none() && self.t.is_finite() && t > self.t {
            self.period = Some(t - self.t);
        }
        if !self.first_t.is_finite() {
            self.first_t = t;
        }
        self.t = t;
        self.values.clear();
        self.values.extend_from_slice(vals);
        self.used = false;
    }

    /// Its values are of use at time `t`: it has a value, not older than 1.5 periods.
    fn fresh_at(&self, t: f64) -> bool {
        self.t.is_finite() && self.period.is_none_or(|p| t - self.t <= GAP_PERIODS * p)
    }
}

/// Rows at the base's times from the updates of several sources, in time order.
pub(crate) struct Aligner {
    width: usize,
    base: usize,
    sources: Vec<Source>,
    /// Updates not yet applied: (source, time), their values in `queue_values` in order.
    queue: VecDeque<(usize, f64)>,
    queue_values: VecDeque<f64>,
    /// The base's latest update, whose row waits for the updates of the same instant.
    pending: Option<f64>,
    /// Time of the last row (`-inf` before the first).
    last_row: f64,
    /// Finished rows, `width + 1` numbers each (time first).
    rows: VecDeque<f64>,
    held: Vec<u64>,
    held_rows: u64,
    gap_rows: u64,
    scratch: Vec<f64>,
    finished: bool,
    /// Gap rows in a row, and when the gap began.
    gap_run: u64,
    gap_from: f64,
    /// Why the rows cannot go on.
    failed: Option<String>,
}

/// Rows finished ahead of the reader at most (a long silence of the base gives one gap row per
/// period; they are made as they are read).
const ROWS_AHEAD: usize = 4096;

impl Aligner {
    /// An aligner of `width` output columns fed by sources whose columns are `cols[s]` (each
    /// output column fed by one source), clocked by source `base`; `periods[s]` is a source's
    /// nominal period (s) if known.
    pub fn new(
        width: usize,
        cols: Vec<Vec<usize>>,
        periods: Vec<Option<f64>>,
        base: usize,
    ) -> Self {
        let sources = cols
            .into_iter()
            .enumerate()
            .map(|(i, cols)| Source {
                values: vec![f64::NAN; cols.len()],
                cols,
                t: f64::NEG_INFINITY,
                first_t: f64::NEG_INFINITY,
                period: periods
                    .get(i)
                    .copied()
                    .flatten()
                    .filter(|p| p.is_finite() && *p > 0.0),
                used: false,
            })
            .collect();
        Aligner {
            width,
            base,
            sources,
            queue: VecDeque::new(),
            queue_values: VecDeque::new(),
            pending: None,
            last_row: f64::NEG_INFINITY,
            rows: VecDeque::new(),
            held: vec![0; width],
            held_rows: 0,
            gap_rows: 0,
            scratch: Vec::new(),
            finished: false,
            gap_run: 0,
            gap_from: f64::NAN,
            failed: None,
        }
    }

    /// Source `src` has `vals` (one per its column) at time `t` (s); updates come in time
    /// order. A source index out of range is ignored.
    pub fn push(&mut self, src: usize, t: f64, vals: &[f64]) {
        let Some(s) = self.sources.get(src) else {
            return;
        };
        let n = s.cols.len();
        self.queue.push_back((src, t));
        self.queue_values
            .extend((0..n).map(|i| vals.get(i).copied().unwrap_or(f64::NAN)));
        self.drain();
    }

    /// No more updates: the rows still waiting can be finished.
    pub fn finish(&mut self) {
        self.finished = true;
    }

    /// The next finished row (time, then the `width` columns) into `row`; `Ok(false)` if none
    /// is ready (push more, or [`Aligner::finish`]); `Err` says why the rows cannot go on (a
    /// gap of more than [`MAX_GAP_ROWS`] samples of the clock).
    pub fn pop(&mut self, row: &mut [f64]) -> Result<bool, String> {
        if self.rows.len() < self.width + 1 {
            self.drain();
            if self.finished
                && self.queue.is_empty()
                && let Some(t) = self.pending.take()
            {
                self.emit(t, true);
            }
        }
        if self.rows.len() < self.width + 1 {
            return match &self.failed {
                Some(why) => Err(why.clone()),
                None => Ok(false),
            };
        }
        let mut slots = row.iter_mut();
        for (slot, v) in slots.by_ref().zip(self.rows.drain(..self.width + 1)) {
            *slot = v;
        }
        slots.for_each(|s| *s = f64::NAN);
        Ok(true)
    }

    /// Rows in which each output column held a value that an earlier row had already used.
    pub fn held(&self) -> &[u64] {
        &self.held
    }

    /// Rows with at least one held value.
    pub fn held_rows(&self) -> u64 {
        self.held_rows
    }

    /// Rows inserted for a late base sample.
    pub fn gap_rows(&self) -> u64 {
        self.gap_rows
    }

    /// The base's nominal period, s, once known.
    pub fn base_period(&self) -> Option<f64> {
        self.sources.get(self.base).and_then(|s| s.period)
    }

    /// Applies the queued updates as far as the rows they go into are known (and while fewer
    /// than [`ROWS_AHEAD`] rows wait).
    fn drain(&mut self) {
        let finished = self.finished;
        while let Some(&(src, t)) = self.queue.front() {
            if self.rows.len() > ROWS_AHEAD * (self.width + 1) || self.failed.is_some() {
                return;
            }
            if let Some(tb) = self.pending {
                if t > tb {
                    self.pending = None;
                    self.emit(tb, true);
                    continue;
                }
                self.apply_front();
                continue;
            }
            if let Some(p) = self.base_period()
                && self.last_row.is_finite()
            {
                let expected = self.last_row + p;
                let deadline = self.last_row + GAP_PERIODS * p;
                if t > deadline {
                    self.emit(expected, false);
                    continue;
                }
                if src != self.base && t > expected {
                    let base_in_time = self
                        .queue
                        .iter()
                        .any(|&(s, u)| s == self.base && u <= deadline);
                    let past = self.queue.back().is_some_and(|&(_, u)| u > deadline);
                    if !base_in_time {
                        if past || finished {
                            self.emit(expected, false);
                            continue;
                        }
                        return;
                    }
                }
            }
            if src == self.base {
                self.apply_front();
                self.pending = Some(t);
                continue;
            }
            self.apply_front();
        }
    }

    fn apply_front(&mut self) {
        let Some((src, t)) = self.queue.pop_front() else {
            return;
        };
        let Some(s) = self.sources.get_mut(src) else {
            return;
        };
        let n = s.cols.len().min(self.queue_values.len());
        self.scratch.clear();
        self.scratch.extend(self.queue_values.drain(..n));
        s.apply(t, &self.scratch);
    }

    /// Finishes the row at `t`: the base's values if `base_fresh` (a gap row otherwise).
    fn emit(&mut self, t: f64, base_fresh: bool) {
        let start = self.rows.len();
        self.rows.resize(start + self.width + 1, f64::NAN);
        if let Some(slot) = self.rows.get_mut(start) {
            *slot = t;
        }
        let mut any_held = false;
        for (i, s) in self.sources.iter_mut().enumerate() {
            let fresh = if i == self.base {
                base_fresh
            } else {
                s.fresh_at(t)
            };
            if !fresh {
                continue;
            }
            let held = i != self.base && s.used;
            for (&c, &v) in s.cols.iter().zip(&s.values) {
                if let Some(slot) = self.rows.get_mut(start + 1 + c) {
                    *slot = v;
                }
                if held && let Some(h) = self.held.get_mut(c) {
                    *h += 1;
                }
            }
            any_held |= held;
            s.used = true;
        }
        if any_held {
            self.held_rows += 1;
        }
        if base_fresh {
            self.gap_run = 0;
        } else {
            self.gap_rows += 1;
            if self.gap_run == 0 {
                self.gap_from = self.last_row;
            }
            self.gap_run += 1;
            if self.gap_run > MAX_GAP_ROWS {
                self.failed = Some(format!(
                    "no sample of the clock for more than {MAX_GAP_ROWS} of its periods after {} s (a damaged time, or channels that do not belong together)",
                    self.gap_from
                ));
            }
        }
        self.last_row = t;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(a: &mut Aligner) -> Vec<Vec<f64>> {
        let mut out = Vec::new();
        let mut r = vec![0.0; a.width + 1];
        while a.pop(&mut r).unwrap() {
            out.push(r.clone());
        }
        out
    }

    fn same(got: &[Vec<f64>], want: &[&[f64]]) {
        assert_eq!(got.len(), want.len(), "{got:?}");
        for (g, w) in got.iter().zip(want) {
            assert_eq!(g.len(), w.len(), "{got:?}");
            for (x, y) in g.iter().zip(w.iter()) {
                assert!(
                    (x.is_nan() && y.is_nan()) || (x - y).abs() < 1e-12,
                    "{got:?} != {want:?}"
                );
            }
        }
    }

    const N: f64 = f64::NAN;

    #[test]
    fn a_slow_source_is_held_until_it_is_late_and_never_seen_before_its_time() {
        // Base at 1 ms (column 0), a 3 ms source (column 1) whose first sample is at 2 ms.
        let mut a = Aligner::new(2, vec![vec![0], vec![1]], vec![None, None], 0);
        for k in 0..10 {
            let t = k as f64 * 1e-3;
            if k % 3 == 2 && k < 6 {
                a.push(1, t, &[100.0 + k as f64]);
            }
            a.push(0, t, &[k as f64]);
        }
        a.finish();
        same(
            &rows(&mut a),
            &[
                &[0.000, 0.0, N],
                &[0.001, 1.0, N],
                &[0.002, 2.0, 102.0],
                &[0.003, 3.0, 102.0],
                &[0.004, 4.0, 102.0],
                &[0.005, 5.0, 105.0],
                &[0.006, 6.0, 105.0],
                &[0.007, 7.0, 105.0],
                // 3 ms past the last sample of a 3 ms source is 1.0 period: still held;
                // 4 ms past is 1.33; 5 ms past (row 10) would be missing.
                &[0.008, 8.0, 105.0],
                &[0.009, 9.0, 105.0],
            ],
        );
        assert_eq!(a.held(), &[0, 6]);
        assert_eq!(a.held_rows(), 6);
        assert_eq!(a.gap_rows(), 0);
        assert_eq!(a.base_period(), Some(1e-3));
    }

    #[test]
    fn a_stopped_source_becomes_missing_after_one_and_a_half_of_its_periods() {
        let mut a = Aligner::new(2, vec![vec![0], vec![1]], vec![None, Some(2e-3)], 0);
        for k in 0..8 {
            let t = k as f64 * 1e-3;
            if k == 0 {
                a.push(1, t, &[7.0]);
            }
            a.push(0, t, &[k as f64]);
        }
        a.finish();
        let got = rows(&mut a);
        let second: Vec<f64> = got.iter().map(|r| r[2]).collect();
        assert_eq!(&second[..4], &[7.0, 7.0, 7.0, 7.0]);
        assert!(second[4..].iter().all(|v| v.is_nan()), "{second:?}");
    }

    #[test]
    fn a_missing_base_sample_is_a_gap_row_with_the_other_sources_of_its_time() {
        // Base (column 0) every ms but 3 ms missing; a second source every ms, 0.2 ms before.
        let mut a = Aligner::new(2, vec![vec![0], vec![1]], vec![None, None], 0);
        for k in 0..6 {
            let t = k as f64 * 1e-3;
            a.push(1, t - 2e-4 + 1e-3, &[10.0 + k as f64]);
            if k != 3 {
                a.push(0, t + 1e-3, &[k as f64]);
            }
        }
        a.finish();
        same(
            &rows(&mut a),
            &[
                &[0.001, 0.0, 10.0],
                &[0.002, 1.0, 11.0],
                &[0.003, 2.0, 12.0],
                // The gap row at 4 ms sees the second source's 3.8 ms sample, not its 4.8 ms one.
                &[0.004, N, 13.0],
                &[0.005, 4.0, 14.0],
                &[0.006, 5.0, 15.0],
            ],
        );
        assert_eq!(a.gap_rows(), 1);
        assert_eq!(a.held_rows(), 0);
    }

    #[test]
    fn updates_at_the_base_instant_go_into_its_row_in_any_order() {
        let mut a = Aligner::new(3, vec![vec![0], vec![1], vec![2]], vec![None; 3], 1);
        a.push(0, 0.0, &[1.0]);
        a.push(1, 0.0, &[2.0]);
        a.push(2, 0.0, &[3.0]);
        a.push(1, 0.1, &[4.0]);
        a.push(0, 0.1, &[5.0]);
        a.finish();
        same(
            &rows(&mut a),
            &[&[0.0, 1.0, 2.0, 3.0], &[0.1, 5.0, 4.0, 3.0]],
        );
        assert_eq!(a.held(), &[0, 0, 1]);
    }

    #[test]
    fn a_long_silence_of_the_base_gives_one_gap_row_per_period() {
        let mut a = Aligner::new(1, vec![vec![0]], vec![Some(1.0)], 0);
        a.push(0, 0.0, &[1.0]);
        a.push(0, 4.0, &[2.0]);
        a.finish();
        same(
            &rows(&mut a),
            &[&[0.0, 1.0], &[1.0, N], &[2.0, N], &[3.0, N], &[4.0, 2.0]],
        );
        assert_eq!(a.gap_rows(), 3);
    }

    #[test]
    fn a_gap_beyond_the_limit_is_an_error() {
        let mut a = Aligner::new(1, vec![vec![0]], vec![Some(1.0)], 0);
        a.push(0, 0.0, &[1.0]);
        a.push(0, 1.0, &[1.0]);
        a.push(0, 3.0 * MAX_GAP_ROWS as f64, &[2.0]);
        a.finish();
        let mut r = [0.0; 2];
        let mut n = 0;
        let e = loop {
            match a.pop(&mut r) {
                Ok(true) => n += 1,
                Ok(false) => panic!("ended after {n} rows"),
                Err(e) => break e,
            }
        };
        assert!(n as u64 <= MAX_GAP_ROWS + 2 * ROWS_AHEAD as u64, "{n}");
        assert!(e.contains("after 1 s"), "{e}");
    }
}
