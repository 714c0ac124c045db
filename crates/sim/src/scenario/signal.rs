//! Time functions of a scenario: a constant, a piecewise-linear table `[[t, value], ...]`, or a
//! sine (`spec/scenario.md`, `[driver]` and `[bench]`).

use serde::Deserialize;

/// A validated time function.
#[derive(Clone, Debug, PartialEq)]
pub enum Signal {
    /// The same value at every time.
    Constant(f64),
    /// Piecewise-linear through `(t, value)` points with non-decreasing `t` (two points at one
    /// time make a step); held constant before the first and after the last point.
    Table(Vec<(f64, f64)>),
    /// `offset + amplitude · sin(2π · frequency · (t − start))` for `t ≥ start`, `offset` before.
    Sine {
        /// Amplitude, in the signal's unit.
        amplitude: f64,
        /// Frequency, Hz.
        frequency: f64,
        /// Start time, s.
        start: f64,
        /// Value around which it oscillates (default 0).
        offset: f64,
    },
}

impl Signal {
    /// The value at time `t` (s).
    pub fn at(&self, t: f64) -> f64 {
        match self {
            Signal::Constant(v) => *v,
            Signal::Table(points) => table_at(points, t),
            Signal::Sine {
                amplitude,
                frequency,
                start,
                offset,
            } => {
                if t < *start {
                    *offset
                } else {
                    offset + amplitude * (core::f64::consts::TAU * frequency * (t - start)).sin()
                }
            }
        }
    }

    /// Smallest and largest value the signal takes.
    pub fn range(&self) -> (f64, f64) {
        match self {
            Signal::Constant(v) => (*v, *v),
            Signal::Table(points) => points
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                    (lo.min(p.1), hi.max(p.1))
                }),
            Signal::Sine {
                amplitude, offset, ..
            } => (offset - amplitude.abs(), offset + amplitude.abs()),
        }
    }
}

fn table_at(points: &[(f64, f64)], t: f64) -> f64 {
    let Some(first) = points.first() else {
        return 0.0;
    };
    if t <= first.0 {
        return first.1;
    }
    // The last point with time <= t; a step (two points at one time) takes the later value.
    let i = points.partition_point(|p| p.0 <= t);
    match (points.get(i - 1), points.get(i)) {
        (Some(a), Some(b)) => {
            let span = b.0 - a.0;
            if span > 0.0 {
                a.1 + (b.1 - a.1) * (t - a.0) / span
            } else {
                b.1
            }
        }
        (Some(a), None) => a.1,
        _ => first.1,
    }
}

/// The TOML forms of a signal, before validation.
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
pub(crate) enum RawSignal {
    Number(f64),
    Table(Vec<Vec<f64>>),
    Sine { sine: RawSine },
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSine {
    amplitude: f64,
    frequency: f64,
    #[serde(default)]
    start: f64,
    #[serde(default)]
    offset: f64,
}

impl RawSignal {
    /// Checks the form; the error text says what is wrong (the caller adds key and line).
    pub(crate) fn validate(self) -> Result<Signal, String> {
        match self {
            RawSignal::Number(v) if v.is_finite() => Ok(Signal::Constant(v)),
            RawSignal::Number(v) => Err(format!("must be finite, got {v}")),
            RawSignal::Table(rows) => {
                if rows.is_empty() {
                    return Err("a table needs at least one [t, value] row".into());
                }
                let mut points = Vec::with_capacity(rows.len());
                for (i, row) in rows.iter().enumerate() {
                    let &[t, v] = row.as_slice() else {
                        return Err(format!("row {} must be [t, value], got {row:?}", i + 1));
                    };
                    if !t.is_finite() || !v.is_finite() {
                        return Err(format!("row {} must be finite, got {row:?}", i + 1));
                    }
                    if let Some(&(tp, _)) = points.last()
                        && t < tp
                    {
                        return Err(format!(
                            "times must not decrease: row {} has t = {t} after t = {tp}",
                            i + 1
                        ));
                    }
                    points.push((t, v));
                }
                Ok(Signal::Table(points))
            }
            RawSignal::Sine { sine } => {
                let RawSine {
                    amplitude,
                    frequency,
                    start,
                    offset,
                } = sine;
                if ![amplitude, frequency, start, offset]
                    .iter()
                    .all(|x| x.is_finite())
                {
                    return Err("sine parameters must be finite".into());
                }
                if frequency < 0.0 {
                    return Err(format!("sine frequency must be >= 0, got {frequency}"));
                }
                Ok(Signal::Sine {
                    amplitude,
                    frequency,
                    start,
                    offset,
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_interpolates_holds_and_steps() {
        let s = Signal::Table(vec![(0.0, 0.0), (1.0, 10.0), (2.0, 10.0), (2.0, 20.0)]);
        assert_eq!(s.at(-1.0), 0.0);
        assert_eq!(s.at(0.5), 5.0);
        assert_eq!(s.at(1.5), 10.0);
        assert_eq!(s.at(2.0), 20.0);
        assert_eq!(s.at(9.0), 20.0);
    }

    #[test]
    fn sine_starts_at_its_start() {
        let s = Signal::Sine {
            amplitude: 0.03,
            frequency: 0.5,
            start: 2.0,
            offset: 0.0,
        };
        assert_eq!(s.at(1.0), 0.0);
        assert!((s.at(2.5) - 0.03).abs() < 1e-12);
        assert_eq!(s.range(), (-0.03, 0.03));
    }

    #[test]
    fn bad_tables_are_rejected_with_a_reason() {
        let e = RawSignal::Table(vec![vec![0.0, 1.0], vec![-1.0, 2.0]])
            .validate()
            .unwrap_err();
        assert!(e.contains("row 2"), "{e}");
        let e = RawSignal::Table(vec![vec![0.0]]).validate().unwrap_err();
        assert!(e.contains("[t, value]"), "{e}");
    }
}
