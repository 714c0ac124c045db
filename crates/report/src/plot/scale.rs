//! Axis ranges and tick labels.

use super::PlotError;
use super::model::{Figure, Panel, SeriesStyle};

/// Relative margin added on each side of an automatic range.
const MARGIN: f64 = 0.05;

/// The x range: the fixed one if given, else all finite samples with finite y, padded only
/// when the data has no extent.
pub fn x_range(fig: &Figure<'_>) -> Result<(f64, f64), PlotError> {
    if let Some((lo, hi)) = fig.x_range {
        return checked("x", lo, hi);
    }
    let mut ext = Extent::default();
    for s in fig.panels.iter().flat_map(|p| &p.series) {
        for (&x, &y) in s.x.iter().zip(s.y) {
            if y.is_finite() {
                ext.add(x);
            }
        }
    }
    Ok(match ext.get() {
        Some((lo, hi)) if hi > lo => (lo, hi),
        Some((lo, _)) => widen(lo),
        None => (0.0, 1.0),
    })
}

/// The y range of a panel: the fixed one if given, else the finite samples whose x lies in
/// `[x_lo, x_hi]` (and their negatives for mirrored thresholds), with a 5 % margin.
pub fn y_range(panel: &Panel<'_>, x_lo: f64, x_hi: f64) -> Result<(f64, f64), PlotError> {
    if let Some((lo, hi)) = panel.y_range {
        return checked(&panel.y_label, lo, hi);
    }
    let mut ext = Extent::default();
    for s in &panel.series {
        let mirrored = matches!(s.style, SeriesStyle::Threshold { mirrored: true });
        for (&x, &y) in s.x.iter().zip(s.y) {
            if x >= x_lo && x <= x_hi {
                ext.add(y);
                if mirrored {
                    ext.add(-y);
                }
            }
        }
    }
    Ok(match ext.get() {
        Some((lo, hi)) => pad(lo, hi),
        None => (-1.0, 1.0),
    })
}

fn checked(axis: &str, lo: f64, hi: f64) -> Result<(f64, f64), PlotError> {
    if lo.is_finite() && hi.is_finite() && lo < hi {
        Ok((lo, hi))
    } else {
        Err(PlotError::InvalidRange {
            axis: axis.to_owned(),
            lo,
            hi,
        })
    }
}

/// Min and max of the finite values seen.
#[derive(Default)]
struct Extent(Option<(f64, f64)>);

impl Extent {
    fn add(&mut self, v: f64) {
        if v.is_finite() {
            self.0 = Some(match self.0 {
                Some((lo, hi)) => (lo.min(v), hi.max(v)),
                None => (v, v),
            });
        }
    }

    fn get(&self) -> Option<(f64, f64)> {
        self.0
    }
}

/// Adds the margin; a constant (or numerically constant) signal gets a band around its value.
fn pad(lo: f64, hi: f64) -> (f64, f64) {
    let span = hi - lo;
    let scale = lo.abs().max(hi.abs());
    // lo and hi are finite, so span is never NaN.
    if span <= 1e-9 * scale {
        return widen(0.5 * lo + 0.5 * hi);
    }
    let m = MARGIN * span;
    let (a, b) = (lo - m, hi + m);
    if a.is_finite() && b.is_finite() {
        (a, b)
    } else {
        (lo, hi)
    }
}

/// A range around a single value `c`: `c ± 10 %`, or `±1` around zero.
fn widen(c: f64) -> (f64, f64) {
    let half = if c == 0.0 { 1.0 } else { 0.1 * c.abs() };
    let (a, b) = (c - half, c + half);
    if a < b && a.is_finite() && b.is_finite() {
        (a, b)
    } else {
        (-1.0, 1.0)
    }
}

/// Formats tick labels for an axis spanning `lo..hi` with at most `n` labels: as many digits
/// as the tick spacing needs (so `1700000000.25` stays exact next to `1700000000.5`), trailing
/// zeros trimmed, scientific notation when the spacing is large or every value is tiny.
#[derive(Debug, Clone, Copy)]
pub struct TickFormat {
    /// Decimals in fixed notation, or of the mantissa in scientific notation.
    decimals: usize,
    scientific: bool,
    /// Values smaller in magnitude than this are rounding noise of a zero tick.
    zero: f64,
}

impl TickFormat {
    pub fn new(lo: f64, hi: f64, n: usize) -> Self {
        let step = (hi - lo).abs() / n.max(1) as f64;
        let magnitude = lo.abs().max(hi.abs());
        let scientific = step >= 1e5 || (magnitude > 0.0 && magnitude < 1e-3);
        let valid = step > 0.0 && step.is_finite();
        // One digit more than the spacing's leading digit: ticks fall on 1, 2, 2.5 or 5 steps.
        let digits = |d: f64, max: f64| d.clamp(0.0, max) as usize;
        let decimals = match (valid, scientific) {
            (false, _) => 3,
            (true, false) => digits((-step.log10()).ceil() + 1.0, 12.0),
            (true, true) => digits((magnitude / step).log10().ceil() + 1.0, 15.0),
        };
        Self {
            decimals,
            scientific,
            zero: if valid { 1e-9 * step } else { 0.0 },
        }
    }

    pub fn format(&self, v: f64) -> String {
        if v.abs() <= self.zero {
            return "0".to_owned();
        }
        if self.scientific {
            let s = format!("{v:.*e}", self.decimals);
            return match s.split_once('e') {
                Some((m, e)) => format!("{}e{e}", trim(m)),
                None => s,
            };
        }
        let s = trim(&format!("{v:.*}", self.decimals)).to_owned();
        if s == "-0" { "0".to_owned() } else { s }
    }
}

fn trim(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::{Panel, Series};

    #[test]
    fn constant_series_gets_a_band_around_its_value() {
        let x = [0.0, 1.0, 2.0];
        let y = [5.0; 3];
        let p = Panel::new("", "").with(Series::solid("c", &x, &y));
        assert_eq!(y_range(&p, 0.0, 2.0).unwrap(), (4.5, 5.5));
        let z = [0.0; 3];
        let p = Panel::new("", "").with(Series::solid("z", &x, &z));
        assert_eq!(y_range(&p, 0.0, 2.0).unwrap(), (-1.0, 1.0));
    }

    #[test]
    fn range_uses_only_visible_finite_samples_and_mirrors_thresholds() {
        let x = [0.0, 1.0, 2.0, 3.0];
        let y = [1.0, f64::INFINITY, 3.0, 100.0];
        let th = [2.0; 4];
        let p = Panel::new("", "")
            .with(Series::solid("s", &x, &y))
            .with(Series::threshold("th", &x, &th, true));
        // Visible x in [0, 2]: y in {1, 3}, thresholds {2, -2} -> [-2, 3], 5 % of 5 each side.
        let (lo, hi) = y_range(&p, 0.0, 2.0).unwrap();
        assert!(
            (lo + 2.25).abs() < 1e-12 && (hi - 3.25).abs() < 1e-12,
            "{lo} {hi}"
        );
    }

    #[test]
    fn empty_and_bad_ranges() {
        let p = Panel::new("", "");
        assert_eq!(y_range(&p, 0.0, 1.0).unwrap(), (-1.0, 1.0));
        assert!(y_range(&p.clone().with_y_range(1.0, 1.0), 0.0, 1.0).is_err());
        assert!(y_range(&p.with_y_range(f64::NAN, 1.0), 0.0, 1.0).is_err());
        let f = Figure::new("", "");
        assert_eq!(x_range(&f).unwrap(), (0.0, 1.0));
        assert!(x_range(&f.with_x_range(2.0, 1.0)).is_err());
    }

    #[test]
    fn x_range_spans_samples_with_finite_y() {
        let x = [f64::NAN, -1.0, 0.5, 4.0];
        let y = [0.0, 1.0, 1.0, f64::NAN];
        let f = Figure::new("", "").with_panel(Panel::new("", "").with(Series::solid("", &x, &y)));
        assert_eq!(x_range(&f).unwrap(), (-1.0, 0.5));
    }

    #[test]
    fn tick_labels() {
        let f = TickFormat::new(0.0, 10.0, 10);
        assert_eq!(f.format(2.0), "2");
        assert_eq!(f.format(2.5), "2.5");
        let f = TickFormat::new(0.0, 0.3, 6);
        assert_eq!(f.format(0.1 + 0.2), "0.3");
        assert_eq!(f.format(-1e-17), "0");
        let f = TickFormat::new(0.0, 2e6, 5);
        assert_eq!(f.format(1.5e6), "1.5e6");
        assert_eq!(f.format(0.0), "0");
        let f = TickFormat::new(0.0, 5e-4, 5);
        assert_eq!(f.format(2.5e-4), "2.5e-4");
        // Absolute timestamps: large values, small spacing, fixed notation with every digit.
        let f = TickFormat::new(1.7e9, 1.7e9 + 1.0, 4);
        assert_eq!(f.format(1.7e9 + 0.25), "1700000000.25");
        // Large values and spacing: the mantissa keeps the digits that differ between ticks.
        let f = TickFormat::new(1e12, 1e12 + 1e6, 5);
        assert_eq!(f.format(1e12 + 2e5), "1.0000002e12");
    }
}
