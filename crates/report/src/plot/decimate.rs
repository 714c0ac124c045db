//! From samples to drawable polylines: gaps at NaN, infinities skipped, and long series reduced
//! to what a pixel column can show.
//!
//! The reduction is M4 aggregation (U. Jugel et al., "M4: A Visualization-Oriented Time Series
//! Data Aggregation", PVLDB 7(10), 2014): within each run of consecutive samples that fall into
//! one pixel column, only the first, the minimum, the maximum and the last sample are kept, in
//! their original order. A line through those points rasterises to the same pixels as the line
//! through all samples, and each column keeps its exact minimum and maximum (the envelope).

/// A point in data coordinates.
pub type Point = (f64, f64);

/// Samples per pixel column above which a series is decimated.
pub const POINTS_PER_COLUMN: usize = 4;

/// Splits `(x, y)` into polylines and, when there are more than
/// [`POINTS_PER_COLUMN`]` * columns` samples, decimates them onto `columns` pixel columns
/// spanning `[x_lo, x_hi]`.
///
/// NaN in `x` or `y` ends a polyline; a sample with an infinite coordinate is dropped. Samples
/// outside `[x_lo, x_hi]` are kept (one bin each side) so lines reach the plot edge after
/// clipping. Extra samples of the longer slice are ignored; callers check lengths first.
pub fn polylines(x: &[f64], y: &[f64], x_lo: f64, x_hi: f64, columns: usize) -> Vec<Vec<Point>> {
    let n = x.len().min(y.len());
    let decimate = columns > 0 && n > POINTS_PER_COLUMN.saturating_mul(columns);
    let binner = Binner::new(x_lo, x_hi, columns);
    let mut out = Vec::new();
    let mut line: Vec<Point> = Vec::new();
    let mut bin: Option<Bin> = None;
    for (i, (&xi, &yi)) in x.iter().zip(y).enumerate() {
        if xi.is_nan() || yi.is_nan() {
            if let Some(b) = bin.take() {
                b.emit(&mut line);
            }
            if !line.is_empty() {
                out.push(std::mem::take(&mut line));
            }
            continue;
        }
        if xi.is_infinite() || yi.is_infinite() {
            continue;
        }
        if !decimate {
            line.push((xi, yi));
            continue;
        }
        let col = binner.column(xi);
        match bin.as_mut() {
            Some(b) if b.col == col => b.add(i, xi, yi),
            _ => {
                if let Some(b) = bin.replace(Bin::start(col, i, xi, yi)) {
                    b.emit(&mut line);
                }
            }
        }
    }
    if let Some(b) = bin.take() {
        b.emit(&mut line);
    }
    if !line.is_empty() {
        out.push(line);
    }
    out
}

/// Maps x to a pixel column; everything left of the range is column -1, right of it `columns`.
struct Binner {
    lo: f64,
    hi: f64,
    per_unit: f64,
    columns: i64,
}

impl Binner {
    fn new(lo: f64, hi: f64, columns: usize) -> Self {
        let columns = i64::try_from(columns).unwrap_or(i64::MAX);
        let span = hi - lo;
        let per_unit = if span > 0.0 && span.is_finite() {
            columns as f64 / span
        } else {
            0.0
        };
        Self {
            lo,
            hi,
            per_unit,
            columns,
        }
    }

    fn column(&self, x: f64) -> i64 {
        if x < self.lo {
            -1
        } else if x > self.hi {
            self.columns
        } else {
            // Float-to-int `as` saturates; `min` puts x == hi into the last column.
            (((x - self.lo) * self.per_unit).floor() as i64).min(self.columns - 1)
        }
    }
}

/// A sample with its index in the series, to restore the original order.
#[derive(Clone, Copy)]
struct Indexed {
    i: usize,
    p: Point,
}

/// First, minimum, maximum and last sample of a run within one column.
struct Bin {
    col: i64,
    first: Indexed,
    min: Indexed,
    max: Indexed,
    last: Indexed,
}

impl Bin {
    fn start(col: i64, i: usize, x: f64, y: f64) -> Self {
        let s = Indexed { i, p: (x, y) };
        Self {
            col,
            first: s,
            min: s,
            max: s,
            last: s,
        }
    }

    fn add(&mut self, i: usize, x: f64, y: f64) {
        let s = Indexed { i, p: (x, y) };
        if y < self.min.p.1 {
            self.min = s;
        }
        if y > self.max.p.1 {
            self.max = s;
        }
        self.last = s;
    }

    /// Appends the kept samples in series order, each once.
    fn emit(self, line: &mut Vec<Point>) {
        let mut kept = [self.first, self.min, self.max, self.last];
        kept.sort_unstable_by_key(|s| s.i);
        let mut prev = None;
        for s in kept {
            if prev != Some(s.i) {
                line.push(s.p);
                prev = Some(s.i);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Per-column (min, max) of y over the points whose x falls in that column.
    fn envelope(points: impl Iterator<Item = Point>, columns: usize) -> Vec<(f64, f64)> {
        let binner = Binner::new(0.0, 1.0, columns);
        let mut env = vec![(f64::INFINITY, f64::NEG_INFINITY); columns];
        for (x, y) in points {
            let c = usize::try_from(binner.column(x)).unwrap();
            env[c].0 = env[c].0.min(y);
            env[c].1 = env[c].1.max(y);
        }
        env
    }

    #[test]
    fn decimation_keeps_each_columns_min_and_max() {
        let n = 200_000;
        let columns = 640;
        let x: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
        // Chirp plus a deterministic pseudo-random spike train: many extrema per column.
        let y: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(i, &t)| {
                let spike = if (i * 7919) % 1013 == 0 { 5.0 } else { 0.0 };
                (200.0 * t * t * std::f64::consts::TAU).sin() + spike
            })
            .collect();
        let lines = polylines(&x, &y, 0.0, 1.0, columns);
        assert_eq!(lines.len(), 1);
        let kept = &lines[0];
        assert!(kept.len() <= POINTS_PER_COLUMN * columns, "{}", kept.len());
        assert!(kept.len() >= 2 * columns, "{}", kept.len());
        let raw = envelope(x.iter().copied().zip(y.iter().copied()), columns);
        let dec = envelope(kept.iter().copied(), columns);
        assert_eq!(raw, dec);
        // Order preserved: x is increasing in the input, so it must be in the output.
        assert!(kept.windows(2).all(|w| w[0].0 <= w[1].0));
    }

    #[test]
    fn short_series_are_kept_exactly() {
        let x = [0.0, 0.5, 1.0];
        let y = [1.0, -1.0, 2.0];
        assert_eq!(
            polylines(&x, &y, 0.0, 1.0, 100),
            vec![vec![(0.0, 1.0), (0.5, -1.0), (1.0, 2.0)]]
        );
    }

    #[test]
    fn nan_breaks_and_infinity_is_skipped() {
        let x = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, f64::NAN, 0.7];
        let y = [1.0, f64::NAN, 2.0, f64::INFINITY, 3.0, 4.0, 5.0, 6.0];
        assert_eq!(
            polylines(&x, &y, 0.0, 1.0, 100),
            vec![
                vec![(0.0, 1.0)],
                vec![(0.2, 2.0), (0.4, 3.0), (0.5, 4.0)],
                vec![(0.7, 6.0)]
            ]
        );
    }

    #[test]
    fn nan_breaks_decimated_series_too() {
        let n = 10_000;
        let x: Vec<f64> = (0..n).map(|i| i as f64 / n as f64).collect();
        let mut y: Vec<f64> = x.clone();
        y[n / 2] = f64::NAN;
        let lines = polylines(&x, &y, 0.0, 1.0, 10);
        assert_eq!(lines.len(), 2);
        assert!(lines.iter().all(|l| l.len() <= 4 * 6));
    }

    #[test]
    fn degenerate_inputs_do_not_panic() {
        assert!(polylines(&[], &[], 0.0, 1.0, 100).is_empty());
        let x = vec![0.5; 1000];
        let y: Vec<f64> = (0..1000).map(f64::from).collect();
        // Zero-width range and zero columns: everything lands in one bin or is kept as is.
        let a = polylines(&x, &y, 0.5, 0.5, 10);
        assert_eq!(a.len(), 1);
        assert!(a[0].contains(&(0.5, 0.0)) && a[0].contains(&(0.5, 999.0)));
        assert_eq!(polylines(&x, &y, 0.0, 1.0, 0)[0].len(), 1000);
        let huge = [f64::MAX, -f64::MAX, f64::MIN_POSITIVE];
        assert_eq!(polylines(&huge, &huge, -1.0, 1.0, 0)[0].len(), 3);
    }
}
