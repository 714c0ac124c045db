//! Threshold schemes: `[diagnosis] thresholds = "paper" | "calibrated" | "sequential"` in a
//! scenario or a recording's `meta.toml` chooses the diagnoser's thresholds as a whole before
//! the table's other keys override single settings.
//!
//! | scheme | thresholds | sequential test |
//! | --- | --- | --- |
//! | `paper` | the seed paper's adaptive form (section 2.7, eqs. 45-46) with the project's hand-set coefficients (`wheeldiag_core` defaults) | none |
//! | `calibrated` | the same forms fitted to fault-free data: [`TABLE`] (`campaigns/calibrated.toml`, written by `wheeldiag calibrate`) | none |
//! | `sequential` | the calibrated thresholds | the CUSUM on `|r| / th` of [`TABLE`]'s `sequential.*` keys ([`wheeldiag_core::sequential`]) |
//!
//! [`Scheme::DEFAULT`] is the best-measured one (README, "How good is the diagnosis"). The
//! table was fitted on the e-class sedan with the AC6 drives; its low-level coefficients are
//! shares of `i_max` and of the model's voltages, so they carry over to other motors, and its
//! high-level ones are accelerations of that car.

use std::collections::BTreeMap;
use std::sync::OnceLock;
use wheeldiag_core::integrated::DiagnoserConfig;

/// `campaigns/calibrated.toml`, as built in.
pub const TABLE: &str = include_str!("../../../campaigns/calibrated.toml");

/// The `[diagnosis]` key that names the scheme.
pub const KEY: &str = "thresholds";

/// How the diagnoser's thresholds are set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Scheme {
    /// The seed paper's adaptive thresholds, hand-set coefficients, no sequential test.
    Paper,
    /// Thresholds fitted to fault-free data ([`TABLE`] without its `sequential.*` keys).
    Calibrated,
    /// The calibrated thresholds and the CUSUM beside them ([`TABLE`] in full).
    Sequential,
}

impl Scheme {
    /// The scheme of a `[diagnosis]` table that does not name one.
    pub const DEFAULT: Scheme = Scheme::Sequential;

    /// Every scheme.
    pub const ALL: [Scheme; 3] = [Scheme::Paper, Scheme::Calibrated, Scheme::Sequential];

    /// Its name in `[diagnosis] thresholds`.
    pub const fn name(self) -> &'static str {
        match self {
            Scheme::Paper => "paper",
            Scheme::Calibrated => "calibrated",
            Scheme::Sequential => "sequential",
        }
    }

    /// The scheme called `name`.
    pub fn from_name(name: &str) -> Option<Scheme> {
        Scheme::ALL.into_iter().find(|s| s.name() == name)
    }

    /// `base` with this scheme's settings applied over it (the paper's: `base` as it is), or
    /// the first setting of the built-in table that the core refuses.
    pub fn apply(self, base: &DiagnoserConfig) -> Result<DiagnoserConfig, String> {
        let sequential = match self {
            Scheme::Paper => return Ok(*base),
            Scheme::Calibrated => false,
            Scheme::Sequential => true,
        };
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
}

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_built_in_table_applies_and_changes_only_thresholds_and_debounce() {
        let base = DiagnoserConfig::default();
        let c = Scheme::Calibrated.apply(&base).unwrap();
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
        let seq = Scheme::Sequential.apply(&base).unwrap();
        assert!(seq.high.sequential.any() && seq.low.sequential.any());
        assert_eq!(seq.high.thresholds, c.high.thresholds);
        assert_eq!(c.high.residual, base.high.residual);
        assert_eq!(Scheme::Paper.apply(&base).unwrap(), base);
        assert!(
            c.high
                .thresholds
                .iter()
                .all(|t| t.c0.is_finite() && t.c0 >= 0.0)
        );
    }

    #[test]
    fn the_sequential_scheme_keeps_the_calibrated_drift_of_each_low_level_residual() {
        let seq = Scheme::Sequential
            .apply(&DiagnoserConfig::default())
            .unwrap();
        let s = settings().unwrap();
        let phase = s["lowlevel.sequential.phase_drift"];
        let position = s["lowlevel.sequential.position_drift"];
        assert_ne!(phase, position, "the table no longer tells them apart");
        assert_eq!(seq.low.sequential.drift, [phase, phase, position]);
    }

    fn configured(table: &[(&str, toml::Value)]) -> Result<(Scheme, DiagnoserConfig), String> {
        let overrides: Vec<wheeldiag_sim::scenario::Override> = table
            .iter()
            .enumerate()
            .map(|(i, (k, v))| wheeldiag_sim::scenario::Override {
                key: (*k).to_string(),
                value: v.clone(),
                line: i + 10,
            })
            .collect();
        let mut model = wheeldiag_core::vehicle::VehicleModelParams::default();
        let mut config = DiagnoserConfig::default();
        crate::diagnose_run::configure(&mut model, &mut config, &overrides)
            .map(|s| (s, config))
            .map_err(|e| e.to_string())
    }

    #[test]
    fn the_table_names_the_scheme_and_its_other_keys_override_it_in_any_order() {
        let (s, c) = configured(&[]).unwrap();
        assert_eq!(
            (s, c),
            (
                Scheme::DEFAULT,
                Scheme::DEFAULT.apply(&DiagnoserConfig::default()).unwrap()
            )
        );
        let r1 = ("threshold.r1.c0", toml::Value::Float(99.0));
        let seq = ("thresholds", toml::Value::String("sequential".into()));
        for table in [vec![r1.clone(), seq.clone()], vec![seq.clone(), r1.clone()]] {
            let (s, c) = configured(&table).unwrap();
            assert_eq!(s, Scheme::Sequential);
            assert!(c.high.sequential.any());
            assert_eq!(c.high.thresholds[0].c0, 99.0);
        }
        let (s, c) = configured(&[("thresholds", toml::Value::String("paper".into()))]).unwrap();
        assert_eq!((s, c), (Scheme::Paper, DiagnoserConfig::default()));
    }

    #[test]
    fn a_scheme_that_does_not_exist_is_an_error_naming_the_key_and_line() {
        for v in [
            toml::Value::String("adaptive".into()),
            toml::Value::Integer(1),
        ] {
            let e = configured(&[("thresholds", v)]).unwrap_err();
            assert!(
                e.contains("line 10") && e.contains("diagnosis.thresholds"),
                "{e}"
            );
            assert!(e.contains("\"calibrated\""), "{e}");
        }
    }

    #[test]
    fn names_round_trip() {
        for s in Scheme::ALL {
            assert_eq!(Scheme::from_name(s.name()), Some(s));
        }
        assert_eq!(Scheme::from_name("Paper"), None);
    }
}
