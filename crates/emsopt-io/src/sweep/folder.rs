//! A sweep run into a folder from start to end, as `emsopt sweep` and Python's
//! `sweep(out=…)` run it: the points of a shard, the folder named, created, locked and
//! bound (grown, refused or started afresh), the points not yet done run, the results
//! collated; and a merge of shards the same way. The front ends print what these return
//! and draw the figures from its digest.

use super::DROPPED_JSONL;
use super::{collate_into, merge_sources, run, BoundDir, Collated, Mode, Point, RunReport, Sweep};
use crate::error::{Error, Result};
use emsopt_core::progress::Progress;
use std::path::{Path, PathBuf};

/// The points of `sweep` a run takes: all of them, or shard `K/N`'s.
pub fn points_of(sweep: &Sweep, shard: Option<(usize, usize)>) -> Vec<&Point> {
    match shard {
        Some((k, n)) => sweep.shard(k, n),
        None => sweep.points.iter().collect(),
    }
}

/// The folder a sweep file's run writes into when none is given: `STEM_sweep` beside the
/// file, `STEM_sweep_shardK-of-N` for a shard.
pub fn default_out(file: &Path, shard: Option<(usize, usize)>) -> PathBuf {
    let stem = file
        .file_stem()
        .map_or("sweep".into(), |s| s.to_string_lossy().into_owned());
    let suffix = shard.map_or(String::new(), |(k, n)| format!("_shard{k}-of-{n}"));
    file.with_file_name(format!("{stem}_sweep{suffix}"))
}

/// Something a user should hear before a sweep runs.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Note {
    /// What binding did: the records growing kept and moved (with the run's report).
    Grown(String),
    /// A warning: the folder has no file locks.
    Unlocked(String),
}

/// What a user should hear about binding `bound`, before anything runs: what growing kept
/// and moved, and a folder without file locks.
pub fn binding_notes(bound: &BoundDir) -> Vec<Note> {
    let mut notes = Vec::new();
    if let Some(g) = bound.grown() {
        notes.push(Note::Grown(format!(
            "the sweep changed over the same base: kept {} finished points{}",
            g.kept,
            if g.dropped > 0 {
                format!(
                    ", moved {} that are not among this run's points to {DROPPED_JSONL} (a value removed, a data file a point names changed, or a point now in another shard)",
                    g.dropped
                )
            } else {
                String::new()
            }
        )));
    }
    if !bound.locked() {
        notes.push(Note::Unlocked(format!(
            "note: {} is on a file system without file locks: run one sweep into it at a time",
            bound.path().display()
        )));
    }
    notes
}

/// `dir` created if missing, then checked writable.
fn create(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|cause| Error::Io {
        path: dir.display().to_string(),
        action: "cannot create the output folder",
        cause,
    })?;
    crate::output::prepare_dir(dir)
}

/// What [`run_into`] did, and the folder, still locked.
#[derive(Debug)]
pub struct FolderRun {
    /// The folder, locked and bound until this is dropped: write the figures first.
    pub folder: BoundDir,
    /// The points run now, skipped and failed.
    pub report: RunReport,
    /// Wall-clock time of the points' run, s.
    pub seconds: f64,
    /// The collated results (`results.*`, `sweep_summary.json` written).
    pub collated: Collated,
}

impl FolderRun {
    /// The line a front end prints after the run: points run, skipped, the time.
    pub fn to_text(&self, points: usize) -> String {
        let r = &self.report;
        format!(
            "{points} points: ran {} ({} failed), skipped {} already done; {:.1} s{}",
            r.ran,
            r.failed,
            r.skipped,
            self.seconds,
            if r.ran > 0 {
                format!(", {:.0} points/min", r.ran as f64 / self.seconds * 60.0)
            } else {
                String::new()
            }
        )
    }
}

/// Runs `points` of `sweep` into `dir` (created if missing): binds the folder
/// ([`BoundDir::open`]: grown over the same base, another base refused unless `fresh`),
/// tells `say` the [`binding_notes`], runs the points not yet done ([`run`]) and collates
/// every point's record ([`collate_into`]).
pub fn run_into(
    sweep: &Sweep,
    points: &[&Point],
    dir: &Path,
    fresh: bool,
    progress: &dyn Progress,
    say: &mut dyn FnMut(&Note),
) -> Result<FolderRun> {
    create(dir)?;
    let bound = BoundDir::open(sweep, points, dir, fresh)?;
    for n in &binding_notes(&bound) {
        say(n);
    }
    let t0 = std::time::Instant::now();
    let report = run(sweep, points, &bound, progress)?;
    let seconds = t0.elapsed().as_secs_f64();
    let own = bound.path().join(super::RESULTS_JSONL);
    let collated = collate_into(bound.path(), sweep, points, &[own], Mode::Run)?;
    Ok(FolderRun {
        folder: bound,
        report,
        seconds,
        collated,
    })
}

/// What [`merge_into`] wrote, and the folder, still locked.
#[derive(Debug)]
pub struct FolderMerge {
    /// The folder, locked and bound until this is dropped: write the figures first.
    pub folder: BoundDir,
    /// What was found and written; what is missing, duplicated or foreign
    /// ([`Collated::is_complete`]).
    pub collated: Collated,
}

/// Merges the shards' folders `dirs` of `sweep` into `out` (created if missing, bound as a
/// run's folder is): refuses a folder of another sweep ([`merge_sources`]).
pub fn merge_into(
    sweep: &Sweep,
    dirs: &[PathBuf],
    out: &Path,
    fresh: bool,
    say: &mut dyn FnMut(&Note),
) -> Result<FolderMerge> {
    let sources = merge_sources(sweep, dirs)?;
    create(out)?;
    let all: Vec<&Point> = sweep.points.iter().collect();
    let bound = BoundDir::open(sweep, &all, out, fresh)?;
    for n in &binding_notes(&bound) {
        say(n);
    }
    let collated = collate_into(bound.path(), sweep, &all, &sources, Mode::Merge)?;
    Ok(FolderMerge {
        folder: bound,
        collated,
    })
}

impl Collated {
    /// What a merge prints: the counts, then up to 20 keys of each kind of gap.
    pub fn merge_text(&self, points: usize, folders: usize) -> String {
        use std::fmt::Write as _;
        let mut o = format!(
            "merged {} of {points} points from {folders} folders; {} missing, {} duplicate, {} not of this sweep\n",
            self.found,
            self.missing.len(),
            self.duplicate.len(),
            self.foreign.len()
        );
        for (what, list) in [
            ("missing", &self.missing),
            ("duplicate", &self.duplicate),
            ("not of this sweep", &self.foreign),
        ] {
            for k in list.iter().take(20) {
                let _ = writeln!(o, "  {what}: {k}");
            }
            if list.len() > 20 {
                let _ = writeln!(o, "  … and {} more {what}", list.len() - 20);
            }
        }
        o
    }
}
