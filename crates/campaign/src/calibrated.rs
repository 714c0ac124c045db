//! The thresholds of the `calibrated` variant (`--baseline`): the `[diagnosis]` table of
//! `campaigns/calibrated.toml`, which `wheeldiag calibrate campaigns/calibration.toml --fit 0.999 --sequential 0.7`
//! wrote (every high-level threshold's shape fitted to the 0.999 quantile of fault-free sustained
//! residuals, then scaled to a budget of 1 false alarm per hour; the low level's scaled). It is
//! applied over a run's own settings, so the variant differs from `full` by these keys only.
//! Its `sequential.*` keys (`--sequential 0.7`: the CUSUM's decision thresholds) are applied
//! by the `sequential` variant only.

use std::collections::BTreeMap;
use std::sync::OnceLock;
use wheeldiag_core::integrated::DiagnoserConfig;

/// `campaigns/calibrated.toml`, as built in.
pub const TABLE: &str = include_str!("../../../campaigns/calibrated.toml");

#[derive(serde::Deserialize)]
struct File {
    diagnosis: BTreeMap<String, f64>,
}

/// The table's settings, parsed once; the error says what is wrong with the built-in file.
pub fn settings() -> Result<&'static BTreeMap<String, f64>, &'static str> {
    static PARSED: OnceLock<Result<BTreeMap<String, f64>, String>> = OnceLock::new();
    PARSED
        .get_or_init(|| {
            toml::from_str::<File>(TABLE)
                .map(|f| f.diagnosis)
                .map_err(|e| format!("campaigns/calibrated.toml: {e}"))
        })
        .as_ref()
        .map_err(String::as_str)
}

/// Whether `key` is a setting of the sequential test (`sequential.*`,
/// `lowlevel.sequential.*`).
pub fn is_sequential(key: &str) -> bool {
    key.starts_with("sequential.") || key.starts_with("lowlevel.sequential.")
}

/// `base` with the calibrated settings applied (those of the sequential test only if
/// `sequential`), or the first setting the core refuses.
pub fn apply(base: &DiagnoserConfig, sequential: bool) -> Result<DiagnoserConfig, String> {
    let mut c = *base;
    let keys = settings()?
        .iter()
        .filter(|(k, _)| sequential || !is_sequential(k));
    for (key, value) in keys {
        c.set(key, *value)
            .map_err(|e| format!("campaigns/calibrated.toml: `{key}`: {e}"))?;
    }
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_built_in_table_applies_and_changes_only_thresholds_and_debounce() {
        let base = DiagnoserConfig::default();
        let c = apply(&base, false).unwrap();
        let s = settings().unwrap();
        assert!(s.len() > 100, "{} settings", s.len());
        // lowlevel.inverter.c_dt_learned: the low-level threshold's term of a learnt dead time.
        assert!(s.keys().all(|k| k.starts_with("threshold.")
            || k.starts_with("lowlevel.threshold.")
            || k.starts_with("lowlevel.inverter.c_")
            || is_sequential(k)
            || k == "debounce.fail_time"));
        assert_ne!(c.high.thresholds, base.high.thresholds);
        assert!(!c.high.sequential.any() && !c.low.sequential.any());
        let seq = apply(&base, true).unwrap();
        assert!(seq.high.sequential.any() && seq.low.sequential.any());
        assert_eq!(seq.high.thresholds, c.high.thresholds);
        assert_eq!(c.high.residual, base.high.residual);
        assert!(
            c.high
                .thresholds
                .iter()
                .all(|t| t.c0.is_finite() && t.c0 >= 0.0)
        );
    }
}
