//! `emsopt sweep`: run a sweep file or merge its shards; what it prints.

use crate::cli::{SweepArgs, SweepCommand};
use crate::progress::Bars;
use anyhow::Result;
use std::path::Path;

/// Writes the figures of a collation into `dir` and prints its summary.
pub(crate) fn finish_sweep(dir: &Path, collated: &emsopt_io::sweep::Collated) -> Result<()> {
    emsopt_report::write_sweep_figures(dir, &collated.digest)?;
    print!("{}", collated.summary.to_text());
    println!("Results in {}", dir.display());
    Ok(())
}

pub(crate) fn sweep(args: SweepArgs, bars: &Bars) -> Result<()> {
    use emsopt_io::sweep::{self, Sweep};
    // What binding kept goes with the run's report; a warning to stderr.
    let mut say = |note: &sweep::Note| match note {
        sweep::Note::Grown(t) => println!("{t}"),
        sweep::Note::Unlocked(t) => eprintln!("{t}"),
    };
    if let Some(SweepCommand::Merge { file, dirs, out }) = args.command {
        let sw = Sweep::read(&file)?;
        let merged = sweep::merge_into(&sw, &dirs, &out, args.fresh, &mut say)?;
        let m = &merged.collated;
        print!("{}", m.merge_text(sw.points.len(), dirs.len()));
        finish_sweep(merged.folder.path(), m)?;
        if !m.is_complete() {
            anyhow::bail!(
                "the merge is incomplete ({} missing, {} duplicate, {} not of this sweep, listed above); {} holds the {} points found",
                m.missing.len(),
                m.duplicate.len(),
                m.foreign.len(),
                out.display(),
                m.found
            );
        }
        return Ok(());
    }
    let file = args.file.ok_or_else(|| {
        anyhow::anyhow!("emsopt sweep: give a sweep file (emsopt sweep SWEEP.toml) or `merge`")
    })?;
    let sw = Sweep::read(&file)?;
    if args.plan {
        println!("{}", serde_json::to_string_pretty(&sw.plan()?)?);
        return Ok(());
    }
    if let Some((k, n)) = args.shard {
        println!("shard {k} of {n}");
    }
    let points = sweep::points_of(&sw, args.shard);
    let out = args
        .out
        .unwrap_or_else(|| sweep::default_out(&file, args.shard));
    let done = sweep::run_into(&sw, &points, &out, args.fresh, bars, &mut say)?;
    println!("{}", done.to_text(points.len()));
    finish_sweep(done.folder.path(), &done.collated)
}
