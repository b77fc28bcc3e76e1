//! The sweep file: [`Sweep`] (its base, strategies and points), read and checked, each point's
//! scenario and fingerprint, a point run into its [`PointRecord`]; the folder's [`Manifest`].

use super::run::StopOnly;
use super::{
    factorial, listed, manifest, point, points_from_csv, prepare, rows, unique, MAX_POINTS,
};
use crate::error::{Error, Result};
use crate::output::Summary;
use crate::scenario::{for_each_string, Scenario};
use emsopt_core::progress::Progress;
use emsopt_core::strategy::Strategy;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// `sweep.json`: what the records in a folder came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// SHA-256 (hex) of the base fingerprint, the points and the data files they name.
    pub fingerprint: String,
    /// SHA-256 (hex) of the version, the resolved base scenario (strategies included) and
    /// the data files it names: a folder whose base fingerprint is this sweep's may grow
    /// into it. Empty in a manifest written before it existed (such a folder cannot grow).
    #[serde(default)]
    pub base_fingerprint: String,
    /// The emsopt version that ran it.
    pub emsopt_version: String,
    /// The sweep file.
    pub sweep: String,
    /// The strategies run at every point.
    pub strategies: Vec<Strategy>,
    /// Number of points of the whole sweep.
    pub points: usize,
    /// Data files whose contents are in the fingerprint.
    pub data_files: Vec<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SweepFile {
    base: Option<String>,
    strategies: Option<Vec<Strategy>>,
    axes: Option<toml::Table>,
    points: Option<Vec<toml::Table>>,
    points_csv: Option<String>,
    design: Option<crate::design::Design>,
}

/// One point of a sweep: values for some scenario keys.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// Position in the sweep (the order of the full factorial or of the list).
    pub index: usize,
    /// `key=value;key=value`, in axis order: the point's identity across runs and shards.
    pub key: String,
    /// `(dotted scenario key, value)`.
    pub params: Vec<(String, toml::Value)>,
}

/// A sweep, resolved.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The sweep file, for messages.
    pub label: String,
    /// The base scenario as a TOML table, every default written out.
    base: toml::Table,
    /// Folder that paths in the base scenario are relative to.
    pub base_dir: PathBuf,
    /// The swept keys, in order.
    pub axes: Vec<String>,
    /// Every point.
    pub points: Vec<Point>,
    /// What a results folder of this sweep records.
    pub manifest: Manifest,
    /// SHA-256 of each data file the base or a point names, by the name given.
    file_digests: std::collections::HashMap<String, [u8; 32]>,
}

/// One point's outcome, one line of `results.jsonl`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PointRecord {
    /// [`Point::index`].
    pub point_index: usize,
    /// [`Point::key`].
    pub point: String,
    /// The point's values by key.
    pub params: serde_json::Map<String, serde_json::Value>,
    /// One summary per strategy (the fields of `summary.json`'s strategies, plus
    /// `gap_to_opti_pct` for RT1 and RT2).
    pub strategies: Vec<serde_json::Value>,
    /// Why the point could not be run (then `strategies` is empty).
    pub error: Option<String>,
    /// [`Sweep::point_fingerprint`] of the point that produced it: what lets a grown sweep
    /// keep it. Absent in records written before it existed (those are run again).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fingerprint: Option<String>,
}

pub(super) fn bad(label: &str, problem: String) -> Error {
    Error::Scenario {
        path: label.to_string(),
        problem,
    }
}

/// A TOML value as a short text for point keys and CSV cells.
pub fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

pub(super) fn to_json(v: &toml::Value) -> serde_json::Value {
    serde_json::to_value(v).unwrap_or(serde_json::Value::Null)
}

impl Sweep {
    /// Reads a sweep file.
    pub fn read(path: &Path) -> Result<Sweep> {
        let text =
            crate::bounded::read_text(path, &crate::bounded::SWEEP, "cannot read the sweep file")?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Sweep::parse(&path.display().to_string(), &text, &dir)
    }

    /// Parses sweep text; `dir` is where `base` and the base's own paths are relative to.
    pub fn parse(label: &str, text: &str, dir: &Path) -> Result<Sweep> {
        let f: SweepFile =
            toml::from_str(text).map_err(|e| bad(label, crate::bounded::toml_problem(text, &e)))?;
        let (scenario, base_dir) = match &f.base {
            Some(b) => {
                let p = dir.join(b);
                let s = Scenario::read(&p)?;
                (s, p.parent().map(Path::to_path_buf).unwrap_or_default())
            }
            None => (Scenario::default(), dir.to_path_buf()),
        };
        if let Some(csv) = &f.points_csv {
            if f.axes.is_some() || f.points.is_some() || f.design.is_some() {
                return Err(bad(label, "points_csv with [axes], points or [design]: give one (points_csv: an explicit list as a CSV file)".into()));
            }
            let mut scenario = scenario;
            let base = prepare(label, &mut scenario, &base_dir, f.strategies.as_deref())?;
            let (axes, points) = points_from_csv(&dir.join(csv))?;
            return Sweep::of_points(label, scenario, base_dir, base, axes, points);
        }
        match (&f.design, &f.points, &f.axes) {
            (Some(_), Some(_), _) | (Some(_), _, Some(_)) => {
                Err(bad(label, "[design] with [axes] or points: give one (axes: full factorial; points: an explicit list; design: sampled points)".into()))
            }
            (Some(d), None, None) => {
                Sweep::sampled(label, scenario, &base_dir, f.strategies.as_deref(), d)
            }
            (None, _, _) => Sweep::new(
                label,
                scenario,
                &base_dir,
                f.strategies.as_deref(),
                f.axes.as_ref(),
                f.points.as_deref(),
            ),
        }
    }

    /// A sweep of `scenario` (its paths relative to `base_dir`): `strategies` in place of
    /// its own, and either `axes` (a full factorial, the last axis fastest) or `points` (an
    /// explicit list), as a sweep file gives them. Every key is checked here, and duplicate
    /// points are found by hashing (linear in the points); the values are checked by
    /// [`Sweep::check_values`], which [`run`](fn@super::run) and [`run_in_memory`](super::run_in_memory) call on the points they
    /// run before they run any.
    pub fn new(
        label: &str,
        mut scenario: Scenario,
        base_dir: &Path,
        strategies: Option<&[Strategy]>,
        axes: Option<&toml::Table>,
        points: Option<&[toml::Table]>,
    ) -> Result<Sweep> {
        let base = prepare(label, &mut scenario, base_dir, strategies)?;
        let (axes, points) = match (axes, points) {
            (Some(_), Some(_)) => {
                return Err(bad(label, "both [axes] and points: give one (axes: full factorial; points: an explicit list)".into()))
            }
            (None, None) => {
                return Err(bad(label, "no [axes], points or [design]: nothing to sweep. Add e.g. [axes] \"battery.capacity_ah\" = [40, 70, 100]".into()))
            }
            (Some(a), None) => factorial(label, a)?,
            (None, Some(list)) => listed(label, list)?,
        };
        Sweep::of_points(label, scenario, base_dir.to_path_buf(), base, axes, points)
    }

    /// A sweep of `scenario` over a sampled design ([`crate::design`]): its points are made
    /// directly, without a points list in between.
    pub fn sampled(
        label: &str,
        mut scenario: Scenario,
        base_dir: &Path,
        strategies: Option<&[Strategy]>,
        design: &crate::design::Design,
    ) -> Result<Sweep> {
        let base = prepare(label, &mut scenario, base_dir, strategies)?;
        let (axes, values) = design.values(label, MAX_POINTS)?;
        let points: Vec<Point> = values
            .chunks(axes.len())
            .enumerate()
            .map(|(i, v)| {
                point(
                    i,
                    axes.iter()
                        .zip(v)
                        .map(|(k, &x)| (k.clone(), toml::Value::Float(x)))
                        .collect(),
                )
            })
            .collect();
        unique(label, &points)?;
        Sweep::of_points(label, scenario, base_dir.to_path_buf(), base, axes, points)
    }

    fn of_points(
        label: &str,
        scenario: Scenario,
        base_dir: PathBuf,
        base: toml::Table,
        axes: Vec<String>,
        points: Vec<Point>,
    ) -> Result<Sweep> {
        let (manifest, file_digests) =
            manifest(label, &base, &base_dir, &points, &scenario.strategies.run)?;
        let sweep = Sweep {
            label: label.to_string(),
            base,
            base_dir,
            axes,
            points,
            manifest,
            file_digests,
        };
        // Every key must name a scenario key: checked now, on each distinct key with its
        // first value (no model is built). The values are checked by `check_values`, on the
        // points a run will run, before it runs any.
        let mut keys = std::collections::HashSet::new();
        for p in &sweep.points {
            for (k, v) in &p.params {
                if keys.insert(k.as_str()) {
                    sweep.scenario(&Point {
                        index: p.index,
                        key: format!("{k}={}", value_text(v)),
                        params: vec![(k.clone(), v.clone())],
                    })?;
                }
            }
        }
        Ok(sweep)
    }

    /// Checks every distinct (key, value) of `points` by building its scenario: a value
    /// that makes no valid scenario is named before any point runs. A shard checks the
    /// values of its own points only.
    pub fn check_values<'a>(&self, points: impl IntoIterator<Item = &'a Point>) -> Result<()> {
        let mut seen = std::collections::HashSet::new();
        for p in points {
            for (k, v) in &p.params {
                if seen.insert((k.as_str(), value_text(v))) {
                    let probe = Point {
                        index: p.index,
                        key: format!("{k}={}", value_text(v)),
                        params: vec![(k.clone(), v.clone())],
                    };
                    self.scenario(&probe)?
                        .build(&format!("{}: {}", self.label, probe.key), &self.base_dir)
                        .map_err(|e| {
                            bad(
                                &self.label,
                                format!("axis value {}: {e}; fix or drop the value", probe.key),
                            )
                        })?;
                }
            }
        }
        Ok(())
    }

    /// The scenario of a point: the base with the point's values set.
    pub fn scenario(&self, p: &Point) -> Result<Scenario> {
        let mut t = self.base.clone();
        for (key, v) in &p.params {
            crate::scenario::set_key(&mut t, key, v.clone())
                .map_err(|m| bad(&self.label, format!("axis {m}")))?;
        }
        let mut s: Scenario = toml::Value::Table(t).try_into().map_err(|e| {
            bad(
                &self.label,
                format!(
                    "point {} ({}): {}",
                    p.index,
                    p.key,
                    crate::bounded::clip_message(&e.to_string())
                ),
            )
        })?;
        s.name = format!("{} [{}]", s.name, p.key);
        Ok(s)
    }

    /// What produced a point's record, as SHA-256 (hex): the base fingerprint, the point's
    /// resolved scenario (the base table with its values set, as TOML) and the bytes of
    /// every data file its values name. Two points with one fingerprint are one scenario, so
    /// a record made for one stands for the other (a grown sweep keeps it); the point's key
    /// and index are not in it, so renumbering does not change it.
    pub fn point_fingerprint(&self, p: &Point) -> Result<String> {
        use sha2::{Digest, Sha256};
        let mut t = self.base.clone();
        for (key, v) in &p.params {
            crate::scenario::set_key(&mut t, key, v.clone())
                .map_err(|m| bad(&self.label, format!("axis {m}")))?;
        }
        let text = toml::to_string(&t).map_err(|e| {
            bad(
                &self.label,
                format!("cannot represent point {}: {e}", p.key),
            )
        })?;
        let mut h = Sha256::new();
        h.update(format!(
            "emsopt point\n{}\n",
            self.manifest.base_fingerprint
        ));
        h.update(&text);
        let mut names = Vec::new();
        for (_, v) in &p.params {
            for_each_string(&mut v.clone(), &mut |s| names.push(s.clone()));
        }
        names.sort_unstable();
        names.dedup();
        for n in names {
            if let Some(d) = self.file_digests.get(&n) {
                h.update(format!("\nfile {n} "));
                h.update(d);
            }
        }
        Ok(hex(&h.finalize()))
    }

    /// The points of shard `k` of `n` (1-based): every point whose index is `k − 1` mod `n`.
    pub fn shard(&self, k: usize, n: usize) -> Vec<&Point> {
        self.points
            .iter()
            .filter(|p| n == 0 || p.index % n == (k.max(1) - 1) % n)
            .collect()
    }

    /// Runs one point: every strategy, summarised. A point that fails is a record with its
    /// error, so a sweep over sizes where some do not work still finishes.
    pub fn run_point(&self, p: &Point) -> PointRecord {
        self.run_point_with(p, &emsopt_core::progress::Silent)
    }

    /// [`Sweep::run_point`], stopping its solves when `stop` asks
    /// ([`Progress::cancelled`]; the record then holds the error `cancelled`).
    pub fn run_point_with(&self, p: &Point, stop: &dyn Progress) -> PointRecord {
        let params = p
            .params
            .iter()
            .map(|(k, v)| (k.clone(), to_json(v)))
            .collect();
        let fingerprint = self.point_fingerprint(p).ok();
        let outcome = self.scenario(p).and_then(|s| {
            let setup = s.build(&format!("{} point {}", self.label, p.index), &self.base_dir)?;
            let study = crate::study::run_keeping(&setup, false, &StopOnly(stop))?;
            Ok(Summary::new(&setup, &study))
        });
        match outcome {
            Ok(summary) => PointRecord {
                point_index: p.index,
                point: p.key.clone(),
                params,
                strategies: rows(&summary),
                fingerprint,
                // A strategy that failed fails the point; the others' rows are kept.
                error: (!summary.failed.is_empty()).then(|| {
                    summary
                        .failed
                        .iter()
                        .map(|f| format!("{}: {}", f.strategy, f.error))
                        .collect::<Vec<_>>()
                        .join("; ")
                }),
            },
            Err(e) => PointRecord {
                point_index: p.index,
                point: p.key.clone(),
                params,
                strategies: Vec::new(),
                error: Some(e.to_string()),
                fingerprint,
            },
        }
    }
}

pub(super) fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}
