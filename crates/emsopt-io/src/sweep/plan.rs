//! What a sweep's scheduler jobs need (`--plan`): the memory per task and of the merge,
//! from measured peaks.

use super::{value_text, Point, Sweep};
use crate::error::Result;
use emsopt_core::strategy::Strategy;
use serde::Serialize;

/// Peak resident memory of one sweep task (one process, one thread) running points of one
/// strategy, MB: measured on the bundled default scenario (the Artemis Rural Road, 1081 s,
/// the default grids and plant), release build, `RAYON_NUM_THREADS=1 /usr/bin/time -v emsopt
/// sweep` on one point per strategy, 2026-12-22. DP1 is over SOC and the polarisation (the
/// default plant; 17 MB without the polarisation); DP2 on a battery without it, the only
/// one it runs on. A task runs its points one after the other and a point its strategies
/// one after the other, so a task's peak is the largest of its strategies'.
pub const MEASURED_PEAK_MB: [(Strategy, f64); 8] = [
    (Strategy::BL1, 8.4),
    (Strategy::OPTI1, 9.5),
    (Strategy::RT1, 8.8),
    (Strategy::DP1, 91.2),
    (Strategy::BL2, 8.6),
    (Strategy::OPTI2, 10.2),
    (Strategy::RT2, 8.6),
    (Strategy::DP2, 22.9),
];

/// The cycle [`MEASURED_PEAK_MB`] was measured on, s.
pub const MEASURED_CYCLE_S: f64 = 1081.0;

/// The memory to ask a scheduler for, per sweep task, MB: the largest measured peak of
/// `strategies` ([`MEASURED_PEAK_MB`]), DP's scaled up by `cycle_s` over the measured cycle
/// (its tables grow with the steps), times 1.5 for headroom, rounded up to 32 MB, at least
/// 64 MB.
pub fn task_memory_mb(strategies: &[Strategy], cycle_s: f64) -> u64 {
    let peak = strategies
        .iter()
        .filter_map(|s| MEASURED_PEAK_MB.iter().find(|(m, _)| m == s))
        .map(|&(s, mb)| {
            if s.method == emsopt_core::strategy::Method::DynamicProgramming {
                mb * (cycle_s / MEASURED_CYCLE_S).max(1.0)
            } else {
                mb
            }
        })
        .fold(0.0, f64::max);
    let mb = (peak * 1.5 / 32.0).ceil() as u64 * 32;
    mb.max(64)
}

/// What `emsopt sweep SWEEP --plan` prints: the sizes a scheduler's jobs need.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Plan {
    /// Points of the whole sweep.
    pub points: usize,
    /// The strategies run at every point.
    pub strategies: Vec<Strategy>,
    /// The longest cycle among the base's and every cycle a point names, s.
    pub longest_cycle_s: f64,
    /// [`task_memory_mb`] of the strategies on the longest cycle.
    pub task_memory_mb: u64,
    /// [`merge_memory_mb`] of the points and strategies.
    pub merge_memory_mb: u64,
}

/// Memory a merge (or a single-folder sweep's collation, [`collate_into`](super::collate_into)) holds besides a
/// fixed 32 MB, per point (the sweep's points, the index of the records) and per point and
/// strategy (the digest), MB: 100 000 points of a two-key design merged peaked at 119 MB with
/// one strategy and 147 MB with two, 10 000 points of two at 44 MB (`/usr/bin/time -v emsopt
/// sweep merge`, release build, 2026-12-22). It took 16 kB per point and strategy (1.6 GB
/// for 100 000 points of BL1) while the records were held as JSON values.
pub const MEASURED_MERGE_MB: (f64, f64) = (0.000_59, 0.000_28);

/// The memory to ask for a merge of `points` points of `strategies` strategies, MB: the
/// measured figures ([`MEASURED_MERGE_MB`]) times 1.25, plus 64 MB, rounded up to 64 MB.
pub fn merge_memory_mb(points: usize, strategies: usize) -> u64 {
    let (per_point, per_record) = MEASURED_MERGE_MB;
    let held = points as f64 * (per_point + strategies.max(1) as f64 * per_record);
    let mb = 64.0 + held * 1.25;
    (mb / 64.0).ceil() as u64 * 64
}

impl Sweep {
    /// The sizes of this sweep's jobs: the points, the strategies and the memory a task asks
    /// for. Builds the base's cycle and every distinct cycle the points name.
    pub fn plan(&self) -> Result<Plan> {
        let mut cycles: Vec<&Point> = Vec::new();
        let mut seen = std::collections::HashSet::new();
        for p in &self.points {
            let named = p
                .params
                .iter()
                .filter(|(k, _)| k.starts_with("cycle."))
                .map(|(k, v)| format!("{k}={}", value_text(v)))
                .collect::<Vec<_>>()
                .join(";");
            if seen.insert(named) {
                cycles.push(p);
            }
        }
        let mut longest_cycle_s: f64 = 0.0;
        for p in cycles {
            let only_cycle = Point {
                index: p.index,
                key: p.key.clone(),
                params: p
                    .params
                    .iter()
                    .filter(|(k, _)| k.starts_with("cycle."))
                    .cloned()
                    .collect(),
            };
            let setup = self
                .scenario(&only_cycle)?
                .build(&format!("{} point {}", self.label, p.index), &self.base_dir)?;
            longest_cycle_s = longest_cycle_s.max(setup.cycle.duration_s());
        }
        let strategies = self.manifest.strategies.clone();
        Ok(Plan {
            points: self.points.len(),
            task_memory_mb: task_memory_mb(&strategies, longest_cycle_s),
            merge_memory_mb: merge_memory_mb(self.points.len(), strategies.len()),
            strategies,
            longest_cycle_s,
        })
    }
}
