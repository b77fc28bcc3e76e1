//! What a sweep's summary and figures read of its records: the [`Digest`] (per point, the
//! swept values and per strategy the saving, RT's gap and ΔSOC), built one record at a time
//! so that a collation or a merge of any size holds only it, and the figures computed from
//! it ([`savings`], [`robustness`], [`SweepSummary`]).

use super::{PointRecord, Sweep};
use crate::error::{Error, Result};
use serde::Serialize;
use std::path::Path;

/// A swept value of a point: its text (as in the point's key and the CSV) and its number
/// when it is one.
#[derive(Clone, Debug, PartialEq)]
pub struct AxisValue {
    /// The value as text: a string as it is, anything else as JSON.
    pub text: String,
    /// The value when it is a number.
    pub number: Option<f64>,
}

/// What the figures read of one strategy's summary at a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Figures {
    /// Index into [`Digest::names`].
    pub name: u32,
    /// `corrected_saving_pct`, when a number.
    pub saving_pct: Option<f64>,
    /// `gap_to_opti_pct`, when a number (RT1 and RT2 with a converged OPTI).
    pub gap_pct: Option<f64>,
    /// `delta_soc_pct`, when a number.
    pub delta_soc_pct: Option<f64>,
}

/// One point of a [`Digest`].
#[derive(Clone, Debug, PartialEq)]
pub struct DigestRow {
    /// [`PointRecord::point`].
    pub point: String,
    /// Whether the point failed (its record has an error).
    pub failed: bool,
    /// Per axis of [`Digest::axes`], the point's value (none where the point has none).
    pub values: Vec<Option<AxisValue>>,
    /// Per strategy with a name, in the record's order.
    pub strategies: Vec<Figures>,
}

/// The part of a sweep's records its summary and figures read, in point order: about
/// 200 bytes a point where a record as JSON values is about 16 kB.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Digest {
    /// The swept keys.
    pub axes: Vec<String>,
    /// The strategies' names, in first-seen order.
    pub names: Vec<String>,
    /// One row per record.
    pub rows: Vec<DigestRow>,
}

/// A figure of a strategy's summary a sweep's figures are drawn of.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Field {
    /// `corrected_saving_pct`.
    Saving,
    /// `gap_to_opti_pct`.
    Gap,
}

impl Figures {
    /// The value of `field`.
    pub fn get(&self, field: Field) -> Option<f64> {
        match field {
            Field::Saving => self.saving_pct,
            Field::Gap => self.gap_pct,
        }
    }
}

impl DigestRow {
    /// `field` of the strategy named by index `name` (its first summary at this point).
    pub fn get(&self, name: u32, field: Field) -> Option<f64> {
        self.strategies
            .iter()
            .find(|s| s.name == name)
            .and_then(|s| s.get(field))
    }
}

impl Digest {
    /// An empty digest of a sweep over `axes`.
    pub fn new(axes: &[String]) -> Self {
        Digest {
            axes: axes.to_vec(),
            ..Default::default()
        }
    }

    /// The digest of `records`, in their order.
    pub fn of(axes: &[String], records: &[PointRecord]) -> Self {
        let mut d = Digest::new(axes);
        for r in records {
            d.push(r);
        }
        d
    }

    /// Adds the next record.
    pub fn push(&mut self, r: &PointRecord) {
        let number = |s: &serde_json::Value, f: &str| s.get(f).and_then(|v| v.as_f64());
        let mut strategies = Vec::with_capacity(r.strategies.len());
        for s in &r.strategies {
            let Some(n) = s.get("name").and_then(|v| v.as_str()) else {
                continue;
            };
            let name = match self.names.iter().position(|m| m == n) {
                Some(i) => i,
                None => {
                    self.names.push(n.to_string());
                    self.names.len() - 1
                }
            } as u32;
            strategies.push(Figures {
                name,
                saving_pct: number(s, "corrected_saving_pct"),
                gap_pct: number(s, "gap_to_opti_pct"),
                delta_soc_pct: number(s, "delta_soc_pct"),
            });
        }
        let values = self
            .axes
            .iter()
            .map(|a| {
                r.params.get(a).map(|v| match v {
                    serde_json::Value::String(s) => AxisValue {
                        text: s.clone(),
                        number: None,
                    },
                    other => AxisValue {
                        text: other.to_string(),
                        number: other.as_f64(),
                    },
                })
            })
            .collect();
        self.rows.push(DigestRow {
            point: r.point.clone(),
            failed: r.error.is_some(),
            values,
            strategies,
        });
    }

    /// The name of a strategy by its index.
    pub fn name(&self, i: u32) -> &str {
        &self.names[i as usize]
    }
}

/// A strategy's corrected saving against its baseline over a sweep.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Saving {
    /// Strategy.
    pub strategy: String,
    /// Points where it ran.
    pub points: usize,
    /// Mean, min and max corrected saving, %.
    pub mean_pct: f64,
    /// Smallest.
    pub min_pct: f64,
    /// Largest.
    pub max_pct: f64,
}

/// [`Saving`] of every strategy in `digest`, in first-seen order.
pub fn savings(digest: &Digest) -> Vec<Saving> {
    let mut per: Vec<(u32, Vec<f64>)> = Vec::new();
    for s in digest.rows.iter().flat_map(|r| &r.strategies) {
        let Some(v) = s.saving_pct else {
            continue;
        };
        match per.iter_mut().find(|p| p.0 == s.name) {
            Some(p) => p.1.push(v),
            None => per.push((s.name, vec![v])),
        }
    }
    per.into_iter()
        .map(|(strategy, v)| {
            let (lo, hi) = v
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                    (a.min(x), b.max(x))
                });
            // + 0.0 turns a −0 of the baselines into 0.
            Saving {
                strategy: digest.name(strategy).to_string(),
                points: v.len(),
                mean_pct: v.iter().sum::<f64>() / v.len() as f64 + 0.0,
                min_pct: lo + 0.0,
                max_pct: hi + 0.0,
            }
        })
        .collect()
}

/// RT's gap to OPTI over a sweep, per RT strategy.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Robustness {
    /// RT1 or RT2.
    pub strategy: String,
    /// Points with both RT and a converged OPTI.
    pub points: usize,
    /// Mean gap of the corrected fuel to OPTI's, %.
    pub mean_gap_pct: f64,
    /// Largest gap, %.
    pub max_gap_pct: f64,
    /// Where the largest gap is.
    pub max_gap_point: String,
    /// Points where RT is not charge sustaining (|ΔSOC| > 1 %).
    pub not_sustaining: usize,
}

/// [`Robustness`] of every RT strategy in `digest`.
pub fn robustness(digest: &Digest) -> Vec<Robustness> {
    let mut out: Vec<Robustness> = Vec::new();
    for r in &digest.rows {
        for s in &r.strategies {
            let Some(gap) = s.gap_pct else {
                continue;
            };
            let name = digest.name(s.name);
            let i = match out.iter().position(|o| o.strategy == name) {
                Some(i) => i,
                None => {
                    out.push(Robustness {
                        strategy: name.to_string(),
                        points: 0,
                        mean_gap_pct: 0.0,
                        max_gap_pct: f64::NEG_INFINITY,
                        max_gap_point: String::new(),
                        not_sustaining: 0,
                    });
                    out.len() - 1
                }
            };
            let o = &mut out[i];
            o.points += 1;
            o.mean_gap_pct += gap;
            if gap > o.max_gap_pct {
                o.max_gap_pct = gap;
                o.max_gap_point = r.point.clone();
            }
            if s.delta_soc_pct.is_some_and(|d| d.abs() > 1.0) {
                o.not_sustaining += 1;
            }
        }
    }
    for o in &mut out {
        o.mean_gap_pct /= o.points.max(1) as f64;
    }
    out.sort_by(|a, b| a.strategy.cmp(&b.strategy));
    out
}

/// What a finished sweep (or merge) reports: `sweep_summary.json` and the printed table.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepSummary {
    /// The sweep file.
    pub sweep: String,
    /// The swept keys.
    pub axes: Vec<String>,
    /// Points collated.
    pub points: usize,
    /// The points that failed.
    pub failed: Vec<String>,
    /// Corrected saving per strategy (printed, not in the JSON file).
    #[serde(skip)]
    pub savings: Vec<Saving>,
    /// RT's gap to OPTI per RT strategy.
    pub rt_robustness: Vec<Robustness>,
}

impl SweepSummary {
    /// The summary of `digest`, the collated points of `sweep`.
    pub fn new(sweep: &Sweep, digest: &Digest) -> Self {
        SweepSummary {
            sweep: sweep.label.clone(),
            axes: sweep.axes.clone(),
            points: digest.rows.len(),
            failed: digest
                .rows
                .iter()
                .filter(|r| r.failed)
                .map(|r| r.point.clone())
                .collect(),
            savings: savings(digest),
            rt_robustness: robustness(digest),
        }
    }

    /// The text `emsopt sweep` prints (the first ten failures named).
    pub fn to_text(&self) -> String {
        use std::fmt::Write as _;
        let mut o = String::new();
        let _ = writeln!(o, "{} points, {} failed", self.points, self.failed.len());
        let _ = writeln!(o, "corrected saving against the baseline [%]:");
        let _ = writeln!(
            o,
            "  {:<8} {:>6} {:>9} {:>9} {:>9}",
            "strategy", "points", "mean", "min", "max"
        );
        for s in &self.savings {
            let _ = writeln!(
                o,
                "  {:<8} {:>6} {:>9.3} {:>9.3} {:>9.3}",
                s.strategy, s.points, s.mean_pct, s.min_pct, s.max_pct
            );
        }
        if !self.rt_robustness.is_empty() {
            let _ = writeln!(
                o,
                "RT's gap to OPTI (corrected fuel), same default gains at every point:"
            );
            for r in &self.rt_robustness {
                let _ = writeln!(
                    o,
                    "  {:<5} mean {:+.3} %, max {:+.3} % at {}; not charge sustaining (|ΔSOC| > 1 %) at {} of {} points",
                    r.strategy, r.mean_gap_pct, r.max_gap_pct, r.max_gap_point, r.not_sustaining, r.points
                );
            }
        }
        for f in self.failed.iter().take(10) {
            let _ = writeln!(o, "failed: {f}");
        }
        o
    }

    /// Writes `sweep_summary.json` into `dir`, atomically.
    pub fn write(&self, dir: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self).map_err(|e| Error::Scenario {
            path: dir.join("sweep_summary.json").display().to_string(),
            problem: format!("cannot represent the summary: {e}"),
        })?;
        crate::output::write_atomic(&dir.join("sweep_summary.json"), text.as_bytes())
    }
}
