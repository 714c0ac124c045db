//! `wheeldiag campaign merge DIR... --out DIR`: combines the output folders of `--shard K/N`
//! slices (or of any runs of one campaign) into one result. The slices must come from the
//! same campaign file (byte for byte); each run index may appear once (or several times
//! with the same result). The merged `metrics.json` is the one an unsharded run writes,
//! because metrics are computed from the runs sorted by index.

use crate::exec::{Campaign, RunRecord};
use crate::{Error, Result};
use std::collections::BTreeMap;
use std::path::Path;

fn read_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|source| Error::File {
        action: "read",
        path: path.to_path_buf(),
        source,
    })
}

/// Reads `runs.jsonl` of an output folder.
pub fn read_records(dir: &Path) -> Result<Vec<RunRecord>> {
    let path = dir.join("runs.jsonl");
    let text = read_text(&path)?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str(l).map_err(|source| Error::RunsLine {
                path: path.clone(),
                line: i + 1,
                source,
            })
        })
        .collect()
}

/// The merged campaign and records (sorted by index), with the indices still missing.
pub fn combine(dirs: &[&Path]) -> Result<(Campaign, Vec<RunRecord>, Vec<u64>)> {
    let Some(first) = dirs.first() else {
        return Err(Error::NoFolders);
    };
    let text_of = |d: &Path| read_text(&d.join("campaign.toml"));
    let text = text_of(first)?;
    let campaign = Campaign::new(&text, &first.join("campaign.toml").display().to_string())?;
    let mut by_index: BTreeMap<u64, RunRecord> = BTreeMap::new();
    for d in dirs {
        if text_of(d)? != text {
            return Err(Error::OtherCampaign {
                dir: d.to_path_buf(),
                first: first.to_path_buf(),
            });
        }
        for r in read_records(d)? {
            let i = r.plan.index;
            if i >= campaign.spec.runs {
                return Err(Error::RunBeyond {
                    dir: d.to_path_buf(),
                    index: i,
                    runs: campaign.spec.runs,
                });
            }
            match by_index.get(&i) {
                Some(old) if *old != r => {
                    return Err(Error::RunDiffers {
                        dir: d.to_path_buf(),
                        index: i,
                    });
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
