//! `wheeldiag campaign merge DIR... --out DIR`: combines the output folders of `--shard K/N`
//! slices (or of any runs of one campaign) into one result. The slices must come from the
//! same campaign file (byte for byte); each run index may appear once (or several times
//! with the same result). The merged `metrics.json` is the one an unsharded run writes,
//! because metrics are computed from the runs sorted by index.

use super::exec::{Campaign, RunRecord};
use anyhow::{Context, Result, anyhow, bail};
use std::collections::BTreeMap;
use std::path::Path;

/// Reads `runs.jsonl` of an output folder.
pub fn read_records(dir: &Path) -> Result<Vec<RunRecord>> {
    let path = dir.join("runs.jsonl");
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("cannot read {}", path.display()))?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str(l).with_context(|| format!("{}: line {}", path.display(), i + 1))
        })
        .collect()
}

/// The merged campaign and records (sorted by index), with the indices still missing.
pub fn combine(dirs: &[&Path]) -> Result<(Campaign, Vec<RunRecord>, Vec<u64>)> {
    let Some(first) = dirs.first() else {
        bail!("merge needs at least one campaign output folder");
    };
    let text_of = |d: &Path| {
        let p = d.join("campaign.toml");
        std::fs::read_to_string(&p).with_context(|| format!("cannot read {}", p.display()))
    };
    let text = text_of(first)?;
    let campaign = Campaign::new(&text, &first.join("campaign.toml").display().to_string())?;
    let mut by_index: BTreeMap<u64, RunRecord> = BTreeMap::new();
    for d in dirs {
        if text_of(d)? != text {
            bail!(
                "{} holds another campaign than {} (campaign.toml differs)",
                d.display(),
                first.display()
            );
        }
        for r in read_records(d)? {
            let i = r.plan.index;
            if i >= campaign.spec.runs {
                bail!(
                    "{}: run {i} is beyond the campaign's {} runs",
                    d.display(),
                    campaign.spec.runs
                );
            }
            match by_index.get(&i) {
                Some(old) if *old != r => {
                    return Err(anyhow!(
                        "{}: run {i} differs from the same run in another folder",
                        d.display()
                    ));
                }
                Some(_) => {}
                None => {
                    by_index.insert(i, r);
                }
            }
        }
    }
    let missing = (0..campaign.spec.runs)
        .filter(|i| !by_index.contains_key(i))
        .collect();
    Ok((campaign, by_index.into_values().collect(), missing))
}
