//! `--shard K/N` from an array job's environment, when the flag is not given
//! (docs/campaigns.md, "K/N from the array job"). The variables are read from a map, not the
//! process, so that they are tested without touching it; the binary passes the process's
//! (those that are valid Unicode).
//!
//! | scheduler | index | count |
//! | --- | --- | --- |
//! | Slurm array job | `SLURM_ARRAY_TASK_ID` (from `SLURM_ARRAY_TASK_MIN`, default 0) | `SLURM_ARRAY_TASK_COUNT` |
//! | Kubernetes indexed Job | `JOB_COMPLETION_INDEX` (0-based) | `--shard-count N` or `WHEELDIAG_SHARD_COUNT` |
//! | AWS Batch array job | `AWS_BATCH_JOB_ARRAY_INDEX` (0-based) | `AWS_BATCH_JOB_ARRAY_SIZE` |
//!
//! Slurm is looked at first, then Kubernetes, then AWS Batch; the first scheduler whose index
//! variable is set decides. Slurm's ids are K = id - min + 1: `--array=1-16` and `--array=0-15`
//! both give 1/16 .. 16/16. A Slurm array with a step (`--array=0-30:2`) has ids that do not
//! map onto 1..N and is refused, as is any value that is not a number, a count of 0 or a K past N.

use crate::exec::Shard;
use std::collections::HashMap;

/// Slurm: this task's id.
pub const SLURM_ID: &str = "SLURM_ARRAY_TASK_ID";
/// Slurm: the number of tasks in the array.
pub const SLURM_COUNT: &str = "SLURM_ARRAY_TASK_COUNT";
/// Slurm: the smallest task id of the array.
pub const SLURM_MIN: &str = "SLURM_ARRAY_TASK_MIN";
/// Slurm: the largest task id of the array (checked against the count when set).
pub const SLURM_MAX: &str = "SLURM_ARRAY_TASK_MAX";
/// Kubernetes indexed Job: this pod's 0-based index.
pub const K8S_INDEX: &str = "JOB_COMPLETION_INDEX";
/// The shard count for a Kubernetes indexed Job (its `completions`), when `--shard-count` is
/// not given.
pub const SHARD_COUNT: &str = "WHEELDIAG_SHARD_COUNT";
/// AWS Batch array job: this child's 0-based index.
pub const AWS_INDEX: &str = "AWS_BATCH_JOB_ARRAY_INDEX";
/// AWS Batch array job: the array's size.
pub const AWS_SIZE: &str = "AWS_BATCH_JOB_ARRAY_SIZE";

/// Why the environment gives no valid shard; every variant names the variable.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ShardEnvError {
    /// A variable is not a non-negative integer.
    #[error("{var}={value:?} is not a non-negative integer")]
    NotANumber {
        /// The variable.
        var: &'static str,
        /// Its value.
        value: String,
    },
    /// The index is set but its count is not.
    #[error("{index} is set but {count} is not (the number of shards)")]
    MissingCount {
        /// The index variable that is set.
        index: &'static str,
        /// What gives the count.
        count: &'static str,
    },
    /// A count of 0.
    #[error("{var}=0: the number of shards must be at least 1")]
    ZeroCount {
        /// The count variable.
        var: &'static str,
    },
    /// The index lies outside the array.
    #[error("{var}={value} gives shard {k} of {n}, outside 1..={n}")]
    OutOfRange {
        /// The index variable.
        var: &'static str,
        /// Its value.
        value: u64,
        /// The 1-based shard it gives (may be 0 or past `n`).
        k: i128,
        /// The count.
        n: u64,
    },
    /// Slurm's id range does not fit its count: an array with a step or with gaps.
    #[error(
        "{SLURM_ARRAY_TASK_MIN}..={SLURM_ARRAY_TASK_MAX} = {min}..={max} holds {span} ids but \
         {SLURM_ARRAY_TASK_COUNT}={count}: an array with a step or gaps (use --array=A-B \
         without :step, or --shard)",
        SLURM_ARRAY_TASK_MIN = SLURM_MIN,
        SLURM_ARRAY_TASK_MAX = SLURM_MAX,
        SLURM_ARRAY_TASK_COUNT = SLURM_COUNT,
        span = max - min + 1
    )]
    SlurmStep {
        /// `SLURM_ARRAY_TASK_MIN`.
        min: u64,
        /// `SLURM_ARRAY_TASK_MAX`.
        max: u64,
        /// `SLURM_ARRAY_TASK_COUNT`.
        count: u64,
    },
}

/// The shard this process runs: `explicit` (`--shard K/N`) when given, else the array job's
/// from `env`, else `None` (the whole campaign). `shard_count` is `--shard-count N`, the count
/// of a Kubernetes indexed Job (it overrides `WHEELDIAG_SHARD_COUNT`).
pub fn resolve(
    explicit: Option<Shard>,
    shard_count: Option<u64>,
    env: &HashMap<String, String>,
) -> Result<Option<Shard>, ShardEnvError> {
    match explicit {
        Some(s) => Ok(Some(s)),
        None => from_env(env, shard_count),
    }
}

/// The shard of an array job from its variables (see the module doc), `None` if no
/// scheduler's index variable is set.
pub fn from_env(
    env: &HashMap<String, String>,
    shard_count: Option<u64>,
) -> Result<Option<Shard>, ShardEnvError> {
    if let Some(id) = number(env, SLURM_ID)? {
        let count = number(env, SLURM_COUNT)?.ok_or(ShardEnvError::MissingCount {
            index: SLURM_ID,
            count: SLURM_COUNT,
        })?;
        let min = number(env, SLURM_MIN)?.unwrap_or(0);
        if let Some(max) = number(env, SLURM_MAX)? {
            if max < min || max - min + 1 != count {
                return Err(ShardEnvError::SlurmStep { min, max, count });
            }
        }
        return shard(
            SLURM_ID,
            id,
            i128::from(id) - i128::from(min) + 1,
            SLURM_COUNT,
            count,
        );
    }
    if let Some(index) = number(env, K8S_INDEX)? {
        let (var, count) = match shard_count {
            Some(n) => ("--shard-count", Some(n)),
            None => (SHARD_COUNT, number(env, SHARD_COUNT)?),
        };
        let count = count.ok_or(ShardEnvError::MissingCount {
            index: K8S_INDEX,
            count: "--shard-count or WHEELDIAG_SHARD_COUNT",
        })?;
        return shard(K8S_INDEX, index, i128::from(index) + 1, var, count);
    }
    if let Some(index) = number(env, AWS_INDEX)? {
        let count = number(env, AWS_SIZE)?.ok_or(ShardEnvError::MissingCount {
            index: AWS_INDEX,
            count: AWS_SIZE,
        })?;
        return shard(AWS_INDEX, index, i128::from(index) + 1, AWS_SIZE, count);
    }
    Ok(None)
}

/// `var`'s value as a number; `None` if unset or empty (Slurm sets no array variables outside
/// an array job, but a wrapper may export them empty).
fn number(env: &HashMap<String, String>, var: &'static str) -> Result<Option<u64>, ShardEnvError> {
    match env.get(var).map(|v| v.trim()) {
        None | Some("") => Ok(None),
        Some(v) => v.parse().map(Some).map_err(|_| ShardEnvError::NotANumber {
            var,
            value: v.to_string(),
        }),
    }
}

/// Checks the 1-based `k` of `n` given by index variable `var` = `value`.
fn shard(
    var: &'static str,
    value: u64,
    k: i128,
    count_var: &'static str,
    n: u64,
) -> Result<Option<Shard>, ShardEnvError> {
    if n == 0 {
        return Err(ShardEnvError::ZeroCount { var: count_var });
    }
    match u64::try_from(k) {
        Ok(k) if (1..=n).contains(&k) => Ok(Some(Shard { k, n })),
        _ => Err(ShardEnvError::OutOfRange { var, value, k, n }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(pairs: &[(&str, &str)]) -> HashMap<String, String> {
        pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect()
    }

    fn ok(pairs: &[(&str, &str)], count: Option<u64>) -> Option<(u64, u64)> {
        match from_env(&env(pairs), count) {
            Ok(s) => s.map(|s| (s.k, s.n)),
            Err(e) => panic!("{pairs:?}: {e}"),
        }
    }

    fn bad(pairs: &[(&str, &str)], count: Option<u64>) -> String {
        match from_env(&env(pairs), count) {
            Ok(s) => panic!("{pairs:?} gave {s:?}"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn no_scheduler_no_shard() {
        assert_eq!(ok(&[("HOME", "/root")], None), None);
        assert_eq!(ok(&[(SLURM_ID, "")], None), None);
    }

    #[test]
    fn slurm_ids_count_from_the_array_minimum() {
        let one_based = [(SLURM_COUNT, "16"), (SLURM_MIN, "1"), (SLURM_MAX, "16")];
        let with = |id: &'static str| {
            let mut v = one_based.to_vec();
            v.push((SLURM_ID, id));
            v
        };
        assert_eq!(ok(&with("1"), None), Some((1, 16)));
        assert_eq!(ok(&with("16"), None), Some((16, 16)));
        // --array=0-15, and without SLURM_ARRAY_TASK_MIN (taken as 0).
        let zero = [(SLURM_ID, "0"), (SLURM_COUNT, "16"), (SLURM_MIN, "0")];
        assert_eq!(ok(&zero, None), Some((1, 16)));
        assert_eq!(
            ok(&[(SLURM_ID, "15"), (SLURM_COUNT, "16")], None),
            Some((16, 16))
        );
        // --array=100-103.
        let high = [
            (SLURM_ID, "102"),
            (SLURM_COUNT, "4"),
            (SLURM_MIN, "100"),
            (SLURM_MAX, "103"),
        ];
        assert_eq!(ok(&high, None), Some((3, 4)));
    }

    #[test]
    fn slurm_bad_values_name_the_variable() {
        let e = bad(&[(SLURM_ID, "three"), (SLURM_COUNT, "4")], None);
        assert_eq!(
            e,
            "SLURM_ARRAY_TASK_ID=\"three\" is not a non-negative integer"
        );
        let e = bad(&[(SLURM_ID, "1")], None);
        assert!(
            e.starts_with("SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT"),
            "{e}"
        );
        let e = bad(&[(SLURM_ID, "4"), (SLURM_COUNT, "4")], None);
        assert_eq!(e, "SLURM_ARRAY_TASK_ID=4 gives shard 5 of 4, outside 1..=4");
        let e = bad(
            &[(SLURM_ID, "0"), (SLURM_COUNT, "4"), (SLURM_MIN, "1")],
            None,
        );
        assert!(e.contains("gives shard 0 of 4"), "{e}");
        let e = bad(&[(SLURM_ID, "0"), (SLURM_COUNT, "0")], None);
        assert!(e.starts_with("SLURM_ARRAY_TASK_COUNT=0"), "{e}");
        let e = bad(&[(SLURM_ID, "1"), (SLURM_COUNT, "-2")], None);
        assert!(e.starts_with("SLURM_ARRAY_TASK_COUNT=\"-2\""), "{e}");
        // --array=0-30:2: 16 tasks over 31 ids.
        let step = [
            (SLURM_ID, "2"),
            (SLURM_COUNT, "16"),
            (SLURM_MIN, "0"),
            (SLURM_MAX, "30"),
        ];
        let e = bad(&step, None);
        assert!(e.contains("with a step"), "{e}");
    }

    #[test]
    fn kubernetes_index_with_a_stated_count() {
        assert_eq!(ok(&[(K8S_INDEX, "0")], Some(8)), Some((1, 8)));
        assert_eq!(
            ok(&[(K8S_INDEX, "7"), (SHARD_COUNT, "8")], None),
            Some((8, 8))
        );
        // --shard-count wins over the variable.
        assert_eq!(
            ok(&[(K8S_INDEX, "7"), (SHARD_COUNT, "4")], Some(8)),
            Some((8, 8))
        );
        let e = bad(&[(K8S_INDEX, "0")], None);
        assert!(e.contains("--shard-count or WHEELDIAG_SHARD_COUNT"), "{e}");
        let e = bad(&[(K8S_INDEX, "8"), (SHARD_COUNT, "8")], None);
        assert_eq!(
            e,
            "JOB_COMPLETION_INDEX=8 gives shard 9 of 8, outside 1..=8"
        );
        let e = bad(&[(K8S_INDEX, "x1")], Some(2));
        assert!(e.starts_with("JOB_COMPLETION_INDEX=\"x1\""), "{e}");
        let e = bad(&[(K8S_INDEX, "0")], Some(0));
        assert!(e.starts_with("--shard-count=0"), "{e}");
        let e = bad(&[(K8S_INDEX, "0"), (SHARD_COUNT, "many")], None);
        assert!(e.starts_with("WHEELDIAG_SHARD_COUNT=\"many\""), "{e}");
    }

    #[test]
    fn aws_batch_index_and_size() {
        assert_eq!(ok(&[(AWS_INDEX, "0"), (AWS_SIZE, "3")], None), Some((1, 3)));
        assert_eq!(ok(&[(AWS_INDEX, "2"), (AWS_SIZE, "3")], None), Some((3, 3)));
        let e = bad(&[(AWS_INDEX, "3"), (AWS_SIZE, "3")], None);
        assert_eq!(
            e,
            "AWS_BATCH_JOB_ARRAY_INDEX=3 gives shard 4 of 3, outside 1..=3"
        );
        let e = bad(&[(AWS_INDEX, "0")], None);
        assert!(e.contains("AWS_BATCH_JOB_ARRAY_SIZE is not"), "{e}");
        let e = bad(&[(AWS_INDEX, "1.5"), (AWS_SIZE, "3")], None);
        assert!(e.starts_with("AWS_BATCH_JOB_ARRAY_INDEX=\"1.5\""), "{e}");
    }

    #[test]
    fn slurm_comes_first_and_an_explicit_shard_wins() {
        let both = env(&[
            (SLURM_ID, "1"),
            (SLURM_COUNT, "2"),
            (AWS_INDEX, "0"),
            (AWS_SIZE, "5"),
        ]);
        let s = from_env(&both, None).ok().flatten().map(|s| (s.k, s.n));
        assert_eq!(s, Some((2, 2)));
        let given = Shard { k: 3, n: 4 };
        assert_eq!(resolve(Some(given), None, &both), Ok(Some(given)));
        // An explicit shard is taken without reading a bad environment.
        let broken = env(&[(SLURM_ID, "x")]);
        assert_eq!(resolve(Some(given), None, &broken), Ok(Some(given)));
        assert!(resolve(None, None, &broken).is_err());
    }
}
