//! DP1 with the alternator current as a second state: the global reference of case study 1
//! when the alternator's current may rise by at most `ΔI_k = rate·Δt_k` per step
//! (`alternator.current_rate_limit_a_per_s`). With the limit, the previous step's current is
//! part of the state, so neither OPTI1 (a constant co-state) nor DP1 (SOC only) is exact.
//!
//! States: SOC on an even grid around SOC(0) × the previous alternator current on an even
//! grid `0..I_top` (`I_top` the largest `i_alt_max` of the drive). Controls: the current
//! grid's points inside the step's admissible interval, plus the interval's floor and the
//! rate limit's ceiling when they fall between grid points, so a binding limit is met
//! exactly. A control on the current grid lands on a grid column; the two extra candidates
//! are interpolated linearly between columns, and SOC linearly between rows.
//!
//! `J_k(x, i_prev) = min_{u ≤ i_prev + ΔI_k} [ ṁ_fuel(u)·Δt + J_{k+1}(x − I_stored(u)·Δt/Q, u) ]`.
//!
//! The stage cost does not depend on `i_prev`, only the feasible set does, and it grows with
//! `i_prev`: so at each SOC node the grid controls are evaluated once and `J_k(x, ·)` is a
//! running minimum over them in increasing current, plus one evaluation of the ceiling per
//! column. A step costs about twice DP1's at the same grid sizes. The first step is free
//! (no previous current), as in every forward simulation. Terminal cost, infeasible cost and
//! forward pass are DP1's ([`crate::case1::dp`]); the table is `(N+1)·n_soc·n_i` values, bounded by
//! [`DpRateSettings::validate_for`] before anything is allocated.

use crate::case1::single::Single;
use crate::case1::SingleNet;
use crate::case1::{SingleController, SingleDecision};
use crate::dp_layers::INFEASIBLE_KG;
use crate::flows::Infeasible;
use crate::minimiser::Linspace;
use rayon::prelude::*;

/// Largest cost-to-go table, bytes (4 GiB): above it the run is refused with what it costs.
pub const MAX_TABLE_BYTES: u64 = 4 << 30;

/// Settings of the rate-limited DP1 (`[strategies.dp_rate]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DpRateSettings {
    /// SOC grid points (≥ 3).
    pub soc_points: usize,
    /// Half-width of the SOC band around SOC(0), fraction of SOC (clipped to the battery
    /// limits).
    pub band: f64,
    /// Points of the previous-current grid over `0..I_top` (≥ 3); also the grid controls.
    pub current_points: usize,
    /// Largest equivalence factor the terminal cost is stiff against.
    pub s_max: f64,
    /// Largest end-point shift that factor may cause, fraction of SOC.
    pub end_tolerance: f64,
}

impl DpRateSettings {
    /// Checks the settings for a drive of `steps` steps, before anything is allocated.
    pub fn validate_for(&self, steps: usize) -> crate::Result<()> {
        for (name, v) in [
            ("band", self.band),
            ("s_max", self.s_max),
            ("end_tolerance", self.end_tolerance),
        ] {
            crate::dp_layers::positive(name, v)?;
        }
        for (name, v) in [
            ("soc_points", self.soc_points),
            ("current_points", self.current_points),
        ] {
            if v < 3 {
                return Err(crate::Error::Parameter {
                    name: name.into(),
                    value: v as f64,
                    problem: "must be at least 3".into(),
                });
            }
        }
        let bytes = (steps as u64 + 1)
            .saturating_mul(self.soc_points as u64)
            .saturating_mul(self.current_points as u64)
            .saturating_mul(8);
        if bytes > MAX_TABLE_BYTES {
            return Err(crate::Error::Parameter {
                name: "soc_points × current_points".into(),
                value: (self.soc_points * self.current_points) as f64,
                problem: format!(
                    "the cost-to-go table would take {:.1} GiB for {} steps (at most {} GiB); lower soc_points or current_points",
                    bytes as f64 / (1u64 << 30) as f64,
                    steps,
                    MAX_TABLE_BYTES >> 30
                ),
            });
        }
        Ok(())
    }
}

/// The cost-to-go tables of a solved rate-limited DP1.
#[derive(Clone, Debug, PartialEq)]
pub struct DpRate {
    soc: Linspace,
    current: Linspace,
    /// `J_k(soc_i, current_j)` at `[(k·n_soc + i)·n_i + j]`, k = 0..=N.
    cost: Vec<f64>,
}

/// Solves the rate-limited DP1 backwards from DP1's terminal cost around `soc0`. The
/// settings must have passed [`DpRateSettings::validate_for`].
pub fn solve_dp_rate(
    net: Single,
    soc0: f64,
    st: &DpRateSettings,
    progress: &dyn crate::progress::Progress,
) -> crate::Result<DpRate> {
    let soc = crate::case1::dp::soc_grid(&net, soc0, st.band, st.soc_points);
    let steps = net.len();
    let i_top = (0..steps)
        .map(|k| net.point(k, soc0).view.step.i_alt_max)
        .fold(0.0, f64::max)
        .max(1e-6);
    let current = Linspace::new(0.0, i_top, st.current_points);
    let (n, m) = (soc.len(), current.len());
    let kappa = crate::case1::dp::terminal_kappa(&net, soc0, st.s_max, st.end_tolerance);
    let layer = n * m;
    let mut cost = vec![0.0; (steps + 1) * layer];
    for (i, row) in cost[steps * layer..].chunks_mut(m).enumerate() {
        let d = soc.get(i) - soc0;
        row.fill(kappa * d * d);
    }
    progress.start(
        "DP1 with the current as a state, backward pass (steps)",
        steps as u64,
    );
    for k in (0..steps).rev() {
        let (head, tail) = cost.split_at_mut((k + 1) * layer);
        let next = &tail[..layer];
        head[k * layer..]
            .par_chunks_mut(m)
            .enumerate()
            .for_each(|(i, row)| {
                let p = net.point(k, soc.get(i));
                fill_row_fast(&p, &soc, &current, next, row);
            });
        progress.advance(1);
        if progress.cancelled() {
            progress.finish();
            return Err(crate::Error::Cancelled);
        }
    }
    progress.finish();
    Ok(DpRate { soc, current, cost })
}

/// `J(x, u)` bilinear on the grids; off the SOC grid, the edge value plus the infeasible
/// cost (as DP1); `u` is inside the current grid by construction (clamped at its ends).
#[inline(always)]
fn interp2(soc: &Linspace, current: &Linspace, j: &[f64], x: f64, u: f64) -> f64 {
    let (n, m) = (soc.len(), current.len());
    let f = (x - soc.lo) / soc.spacing();
    if !(f >= -1e-9 && f <= (n - 1) as f64 + 1e-9) {
        let edge = if f < 0.0 { 0 } else { n - 1 };
        return INFEASIBLE_KG + column(current, &j[edge * m..(edge + 1) * m], u);
    }
    let i = ((f as i64).max(0) as usize).min(n - 2);
    let t = f - i as f64;
    let a = column(current, &j[i * m..(i + 1) * m], u);
    let c = column(current, &j[(i + 1) * m..(i + 2) * m], u);
    a + t * (c - a)
}

/// One SOC row `J(x_i, ·)` interpolated linearly at current `u`.
#[inline(always)]
fn column(current: &Linspace, row: &[f64], u: f64) -> f64 {
    let m = current.len();
    let g = ((u - current.lo) / current.spacing()).clamp(0.0, (m - 1) as f64);
    let j = (g as usize).min(m - 2);
    let t = g - j as f64;
    row[j] + t * (row[j + 1] - row[j])
}

/// Stage fuel plus cost-to-go of control `u` at `p`, kg; `None` above full load.
#[inline(always)]
fn value(p: &SingleNet, soc: &Linspace, current: &Linspace, next: &[f64], u: f64) -> Option<f64> {
    let (m, ib) = p.lean().fuel_and_charge(u)?;
    let dt = p.view.step.dt_s;
    Some(m * dt + interp2(soc, current, next, p.soc - ib * dt / p.capacity_as(), u))
}

crate::cpu::multiversion! {
    /// [`fill_row`] in the build the processor runs best ([`crate::cpu`]).
    fn fill_row_fast['a](
        p: &SingleNet<'a>,
        soc: &Linspace,
        current: &Linspace,
        next: &[f64],
        row: &mut [f64],
    ) -> () = fill_row;
}

/// `J_k(x, ·)` for every previous current on the grid.
#[inline(always)]
fn fill_row(p: &SingleNet, soc: &Linspace, current: &Linspace, next: &[f64], row: &mut [f64]) {
    let Ok((lo, hi)) = p.admissible() else {
        row.fill(INFEASIBLE_KG);
        return;
    };
    let step = p.view.step.alt_step_a;
    let v_lo = value(p, soc, current, next, lo).unwrap_or(INFEASIBLE_KG);
    // Running minimum over the grid controls in increasing current, walked together with
    // the previous-current columns (the ceilings increase with the column too).
    let mut best = v_lo;
    let mut g = 0;
    // Once the ceiling reaches `hi` it repeats: its value is evaluated once.
    let mut top: Option<(f64, f64)> = None;
    for (j, out) in row.iter_mut().enumerate() {
        let ceiling = (current.get(j) + step).min(hi);
        if ceiling < lo - 1e-9 {
            *out = INFEASIBLE_KG;
            continue;
        }
        while g < current.len() && current.get(g) <= ceiling {
            let u = current.get(g);
            if u >= lo {
                if let Some(v) = value(p, soc, current, next, u) {
                    best = best.min(v);
                }
            }
            g += 1;
        }
        let v_top = match top {
            Some((c, v)) if c == ceiling => v,
            _ => {
                let v = value(p, soc, current, next, ceiling.max(lo)).unwrap_or(INFEASIBLE_KG);
                top = Some((ceiling, v));
                v
            }
        };
        *out = best.min(v_top);
    }
}

impl DpRate {
    /// Optimal cost-to-go from `soc` at step 0, kg, with no previous current (the first
    /// step is free): the best column.
    pub fn cost_at_start(&self, soc: f64) -> f64 {
        let m = self.current.len();
        (0..m)
            .map(|j| {
                interp2(
                    &self.soc,
                    &self.current,
                    &self.cost[..self.soc.len() * m],
                    soc,
                    self.current.get(j),
                )
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// The policy that follows the tables.
    pub fn policy(&self) -> DpRatePolicy<'_> {
        DpRatePolicy { dp: self }
    }
}

/// The forward pass of the rate-limited DP1 as a controller: at the actual SOC and previous
/// current (the simulation's [`SingleNet::after`]) it minimises stage fuel plus the next
/// step's interpolated cost-to-go over the same candidates as the backward pass.
#[derive(Clone, Copy, Debug)]
pub struct DpRatePolicy<'a> {
    dp: &'a DpRate,
}

impl SingleController for DpRatePolicy<'_> {
    fn decide(&mut self, p: &SingleNet) -> Result<SingleDecision, Infeasible> {
        let dp = self.dp;
        let layer = dp.soc.len() * dp.current.len();
        let next = &dp.cost[(p.k + 1) * layer..(p.k + 2) * layer];
        let (lo, hi) = p.admissible()?;
        let mut best: Option<(f64, f64)> = None;
        let mut consider = |u: f64| {
            if let Some(v) = value(p, &dp.soc, &dp.current, next, u) {
                if best.is_none_or(|(_, b)| v < b) {
                    best = Some((u, v));
                }
            }
        };
        consider(lo);
        for g in 0..dp.current.len() {
            let u = dp.current.get(g);
            if u > lo && u < hi {
                consider(u);
            }
        }
        consider(hi);
        match best {
            Some((_, v)) if v >= INFEASIBLE_KG => Err(Infeasible::Soc {
                soc: p.soc,
                min: dp.soc.lo,
                max: dp.soc.hi,
            }),
            Some((u, _)) => Ok(SingleDecision {
                i_alt: u,
                ..Default::default()
            }),
            None => Err(Infeasible::Soc {
                soc: p.soc,
                min: dp.soc.lo,
                max: dp.soc.hi,
            }),
        }
    }
}
