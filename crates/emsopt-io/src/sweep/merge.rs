//! The merge's sources: the shards' folders of one sweep.

use super::{read_manifest, Sweep, MANIFEST_JSON, RESULTS_JSONL};
use crate::error::{Error, Result};
use std::path::PathBuf;

/// The `results.jsonl` files of the shards' output folders `dirs` of `sweep`, for
/// [`collate_into`](super::collate_into) with [`Mode::Merge`](super::Mode::Merge). Refuses a folder with no `results.jsonl`, or whose
/// `sweep.json` is missing or belongs to another sweep.
pub fn merge_sources(sweep: &Sweep, dirs: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut all = Vec::new();
    for d in dirs {
        let shown = d.display().to_string();
        let p = d.join(RESULTS_JSONL);
        if !p.exists() {
            return Err(Error::Scenario {
                path: shown,
                problem: format!("no {RESULTS_JSONL} here: is it a shard's output folder?"),
            });
        }
        match read_manifest(d)? {
            Some(m) if m.fingerprint == sweep.manifest.fingerprint => {}
            Some(m) => return Err(Error::Scenario {
                path: shown,
                problem: format!(
                    "these results come from another sweep ({} by emsopt {}): the base scenario, strategies, points, a data file or the version differ from {}; merge only the shards of one sweep",
                    m.sweep, m.emsopt_version, sweep.label
                ),
            }),
            None => return Err(Error::Scenario {
                path: shown,
                problem: format!(
                    "no {MANIFEST_JSON} here, so what produced these results is unknown; rerun that shard"
                ),
            }),
        }
        all.push(p);
    }
    Ok(all)
}
