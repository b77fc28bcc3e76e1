//! Running a sweep's points in parallel into `results.jsonl`, or in memory, and the
//! result tables.

use super::{
    bad, load_records, parquet, table_head, table_rows, BoundDir, Point, PointRecord, Sweep,
    RESULTS_CSV, RESULTS_JSONL,
};
use crate::error::{Error, Result};
use crate::output::Summary;
use emsopt_core::progress::Progress;
use emsopt_core::strategy::{Case, Method, Strategy};
use rayon::prelude::*;
use std::io::Write;
use std::path::Path;

/// Strategy rows of a summary, with RT's gap to its case's OPTI (corrected fuel, %).
pub(super) fn rows(summary: &Summary) -> Vec<serde_json::Value> {
    let opti = |case: Case| {
        summary
            .strategies
            .iter()
            .find(|s| {
                s.strategy == Strategy::new(Method::Optimal, case) && s.converged == Some(true)
            })
            .map(|s| s.fuel_corrected_g)
    };
    summary
        .strategies
        .iter()
        .map(|s| {
            let mut v = serde_json::to_value(s).unwrap_or(serde_json::Value::Null);
            let gap = if s.strategy.method == Method::LambdaControl {
                opti(s.case).map(|o| (s.fuel_corrected_g - o) / o * 100.0)
            } else {
                None
            };
            if let Some(m) = v.as_object_mut() {
                m.insert("gap_to_opti_pct".into(), gap.into());
                // Start-stop's figures as columns of their own (`stops`, `engine_off_s`,
                // `cranking_kj`, `min_cranking_voltage_v`), not one cell of JSON.
                if let Some(serde_json::Value::Object(ss)) = m.remove("start_stop") {
                    m.extend(ss);
                }
            }
            v
        })
        .collect()
}

/// What a run of a sweep did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunReport {
    /// Points run now.
    pub ran: usize,
    /// Points already in `results.jsonl`, skipped.
    pub skipped: usize,
    /// Points (of those run now) that failed, with their error recorded.
    pub failed: usize,
}

/// Runs the `points` not yet in `dir/results.jsonl`, in parallel, appending each record as
/// it finishes (one `write` of one line, then `fsync`), so an interruption loses at most
/// the points in flight.
/// The folder comes locked and bound to the sweep ([`BoundDir::open`]).
pub fn run(
    sweep: &Sweep,
    points: &[&Point],
    dir: &BoundDir,
    progress: &dyn Progress,
) -> Result<RunReport> {
    sweep.check_values(points.iter().copied())?;
    let path = dir.path().join(RESULTS_JSONL);
    let done: std::collections::HashSet<String> = load_records(&path, true)?
        .into_iter()
        .map(|r| r.point)
        .collect();
    let todo: Vec<&Point> = points
        .iter()
        .copied()
        .filter(|p| !done.contains(&p.key))
        .collect();
    let file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .map_err(|cause| Error::Io {
            path: path.display().to_string(),
            action: "cannot open the sweep results for appending",
            cause,
        })?;
    let file = std::sync::Mutex::new(file);
    let failed = std::sync::atomic::AtomicUsize::new(0);
    progress.start("sweep points", todo.len() as u64);
    let result = todo.par_iter().try_for_each(|p| -> Result<()> {
        // A stop starts no further point; the finished ones are in the file.
        if progress.cancelled() {
            return Err(Error::Cancelled);
        }
        let rec = sweep.run_point(p);
        if rec.error.is_some() {
            failed.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
        let mut line = serde_json::to_string(&rec).unwrap_or_default();
        line.push('\n');
        let mut f = file.lock().unwrap_or_else(|e| e.into_inner());
        f.write_all(line.as_bytes())
            .and_then(|_| f.sync_data())
            .map_err(|cause| Error::Io {
                path: path.display().to_string(),
                action: "cannot append a sweep result",
                cause,
            })?;
        drop(f);
        progress.advance(1);
        Ok(())
    });
    progress.finish();
    result?;
    Ok(RunReport {
        ran: todo.len(),
        skipped: points.len() - todo.len(),
        failed: failed.into_inner(),
    })
}

/// Passes on only a stop: a point's own solves do not move the sweep's progress.
pub(super) struct StopOnly<'a>(pub(super) &'a dyn Progress);

impl Progress for StopOnly<'_> {
    fn cancelled(&self) -> bool {
        self.0.cancelled()
    }
}

/// Most threads [`run_in_memory`](super::run_in_memory) starts.
pub const MAX_THREADS: usize = 1024;

/// Runs every point of `sweep` in memory (no results folder), in parallel on `threads`
/// threads (`None`: one per core), and gives the records in point order: the same records
/// whatever the thread count. Stops with [`Error::Cancelled`] when `progress` asks.
pub fn run_in_memory(
    sweep: &Sweep,
    threads: Option<usize>,
    progress: &dyn Progress,
) -> Result<Vec<PointRecord>> {
    sweep.check_values(&sweep.points)?;
    let work = || -> Result<Vec<PointRecord>> {
        progress.start("sweep points", sweep.points.len() as u64);
        let records: Vec<Option<PointRecord>> = sweep
            .points
            .par_iter()
            .map(|p| {
                if progress.cancelled() {
                    return None;
                }
                let r = sweep.run_point_with(p, progress);
                progress.advance(1);
                Some(r)
            })
            .collect();
        progress.finish();
        if progress.cancelled() {
            return Err(Error::Cancelled);
        }
        Ok(records.into_iter().flatten().collect())
    };
    on_threads(&sweep.label, threads, work)
}

/// `work` on a pool of `threads` threads (`None`: the global pool, one per core); the
/// sweep's numbers do not depend on the count.
pub fn on_threads<T: Send>(
    label: &str,
    threads: Option<usize>,
    work: impl FnOnce() -> Result<T> + Send,
) -> Result<T> {
    match threads {
        None => work(),
        Some(n) if (1..=MAX_THREADS).contains(&n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| bad(label, format!("cannot start {n} threads: {e}")))?
            .install(work),
        Some(n) => Err(bad(
            label,
            format!("threads = {n}: give 1 to {MAX_THREADS}, or none for one per core"),
        )),
    }
}

/// The records of `points`, one per point, by index; `(records, missing keys, duplicated
/// keys, keys not among the points)`.
pub fn collate(
    points: &[&Point],
    records: Vec<PointRecord>,
) -> (Vec<PointRecord>, Vec<String>, Vec<String>, Vec<String>) {
    let mut by_key: std::collections::HashMap<String, PointRecord> = Default::default();
    let mut dup = Vec::new();
    let mut foreign = Vec::new();
    let known: std::collections::HashSet<&str> = points.iter().map(|p| p.key.as_str()).collect();
    for r in records {
        if !known.contains(r.point.as_str()) {
            foreign.push(r.point);
        } else if by_key.contains_key(&r.point) {
            dup.push(r.point);
        } else {
            by_key.insert(r.point.clone(), r);
        }
    }
    let mut out = Vec::new();
    let mut missing = Vec::new();
    for p in points {
        match by_key.remove(&p.key) {
            Some(r) => out.push(r),
            None => missing.push(p.key.clone()),
        }
    }
    (out, missing, dup, foreign)
}

/// The joined table: one row per (point, strategy), every parameter and every summary
/// figure; a failed point is one row with its error. `(column names, rows)`; absent cells
/// are `null`. In memory: [`collate_into`](super::collate_into) writes the same table streaming.
pub fn result_table(
    axes: &[String],
    records: &[PointRecord],
) -> (Vec<String>, Vec<Vec<serde_json::Value>>) {
    let all: std::collections::BTreeSet<&String> = records
        .iter()
        .flat_map(|r| &r.strategies)
        .filter_map(|s| s.as_object())
        .flat_map(|m| m.keys())
        .collect();
    let fields = super::collate::with_others(
        records
            .iter()
            .find_map(super::collate::fields_of)
            .unwrap_or_default(),
        all.into_iter(),
    );
    let rows = records
        .iter()
        .flat_map(|r| table_rows(axes, &fields, r))
        .collect();
    (table_head(axes, &fields), rows)
}

/// [`result_table`] as CSV: numbers in full, absent cells empty.
pub fn results_csv(axes: &[String], records: &[PointRecord]) -> Result<String> {
    let (head, rows) = result_table(axes, records);
    let mut w = csv::Writer::from_writer(Vec::new());
    let err = |e: csv::Error| Error::Scenario {
        path: RESULTS_CSV.into(),
        problem: e.to_string(),
    };
    w.write_record(&head).map_err(err)?;
    for row in &rows {
        w.write_record(row.iter().map(parquet::cell_text))
            .map_err(err)?;
    }
    let bytes = w.into_inner().map_err(|e| Error::Scenario {
        path: RESULTS_CSV.into(),
        problem: e.to_string(),
    })?;
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

/// The records of `points` in the folder `dir`, one per point in point order, after a
/// [`run_into`](super::run_into); an error names how many points are still missing (a run that stopped early).
pub fn finished_records(points: &[&Point], dir: &Path) -> Result<Vec<PointRecord>> {
    let records = load_records(&dir.join(RESULTS_JSONL), false)?;
    let (records, missing, _, _) = collate(points, records);
    if !missing.is_empty() {
        return Err(Error::Scenario {
            path: dir.display().to_string(),
            problem: format!(
                "{} of {} points are still missing (the run stopped early); rerun to finish them",
                missing.len(),
                points.len()
            ),
        });
    }
    Ok(records)
}
