//! DP1: backward dynamic programming for case study 1, the global optimum on the same
//! model as every other strategy, to measure how far PMP and RT are from it.
//!
//! State: SOC on an even grid over a band around SOC(0). At each step and grid state the
//! cost-to-go is `J_k(x) = min_u [ ṁ_fuel(u)·Δt + J_{k+1}(x − I_bat(u)·Δt/Q) ]` over the same
//! candidate currents as the PMP search, with `J_{k+1}` interpolated linearly. Infeasible
//! controls and states cost a large finite [`INFEASIBLE_KG`] (no ∞ or NaN arithmetic).
//!
//! **Final state.** A stiff quadratic terminal cost `J_N(x) = κ·(x − x0)²` with
//! `κ = s_max·U_oc·Q / (Q_lhv·2·δ)`: smooth, so interpolating it creates no grid artefact,
//! and stiff enough that the marginal fuel value of stored charge (equivalence factor up to
//! `s_max`) moves the end point by at most `δ` (default 0.005 % SOC). The result is also
//! reported corrected for its small ΔSOC, like every strategy.
//!
//! **Forward pass.** [`DpPolicy`] is a [`Controller1`]: at the actual SOC it minimises the
//! same stage cost plus interpolated cost-to-go, so the trajectory is simulated by the same
//! forward simulation as every other strategy. The state grid is swept in parallel
//! (rayon); each state is computed independently, so the result does not depend on the
//! number of threads.

use crate::hamiltonian::lambda_from_s;
use crate::minimiser::{ControlSet, Linspace};
use crate::single::{Infeasible, Point1, Single};
use crate::strategy::{Controller1, Decision1};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Cost of an infeasible control or state, kg: far above any cycle's fuel, finite.
pub const INFEASIBLE_KG: f64 = 1.0e3;

/// Settings of DP1.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DpSettings {
    /// SOC grid points (≥ 3).
    pub soc_points: usize,
    /// Half-width of the SOC band around SOC(0), % SOC (clipped to the battery limits).
    pub band_pct: f64,
    /// Candidate alternator currents per step, both bounds included.
    pub control_points: usize,
    /// Largest equivalence factor the terminal cost is stiff against.
    pub s_max: f64,
    /// Largest end-point shift that factor may cause, % SOC.
    pub end_tolerance_pct: f64,
}

impl Default for DpSettings {
    fn default() -> Self {
        DpSettings {
            soc_points: 1001,
            band_pct: 4.0,
            control_points: 101,
            s_max: 5.0,
            end_tolerance_pct: 0.005,
        }
    }
}

/// The cost-to-go tables of a solved DP1.
#[derive(Clone, Debug, PartialEq)]
pub struct Dp1 {
    grid: Linspace,
    /// `J_k` for k = 0..=N, row by row.
    cost: Vec<f64>,
    points: usize,
    controls: usize,
}

/// Solves DP1 backwards from the terminal cost around `soc0`.
pub fn solve_dp1(net: Single, soc0: f64, st: &DpSettings) -> Dp1 {
    let b = net.battery;
    let band = st.band_pct / 100.0;
    let grid = Linspace::new(
        (soc0 - band).max(b.soc_min),
        (soc0 + band).min(b.soc_max),
        st.soc_points.max(3),
    );
    let n = grid.len();
    let steps = net.len();
    let u_oc = b.at(soc0).u_oc;
    let price = -lambda_from_s(st.s_max, u_oc, b.capacity_as) / net.drive.lhv_j_per_kg; // kg per unit SOC
    let kappa = price / (2.0 * st.end_tolerance_pct / 100.0);
    let mut cost = vec![0.0; (steps + 1) * n];
    for (i, c) in cost[steps * n..].iter_mut().enumerate() {
        let d = grid.get(i) - soc0;
        *c = kappa * d * d;
    }
    for k in (0..steps).rev() {
        let (head, tail) = cost.split_at_mut((k + 1) * n);
        let next = &tail[..n];
        head[k * n..].par_iter_mut().enumerate().for_each(|(i, c)| {
            let p = net.point(k, grid.get(i));
            *c = best_control(&p, &grid, next, st.control_points).map_or(INFEASIBLE_KG, |(_, v)| v);
        });
    }
    Dp1 {
        grid,
        cost,
        points: n,
        controls: st.control_points,
    }
}

/// `J(x)` interpolated on the grid; outside it, the edge value plus the infeasible cost.
#[inline]
fn interp(grid: &Linspace, j: &[f64], x: f64) -> f64 {
    let n = grid.len();
    let f = (x - grid.lo) / grid.spacing();
    if !(f >= -1e-9 && f <= (n - 1) as f64 + 1e-9) {
        return INFEASIBLE_KG + if f < 0.0 { j[0] } else { j[n - 1] };
    }
    let i = ((f as i64).max(0) as usize).min(n - 2);
    let t = f - i as f64;
    j[i] + t * (j[i + 1] - j[i])
}

/// The control minimising stage fuel plus cost-to-go at one step, with its value.
fn best_control(p: &Point1, grid: &Linspace, next: &[f64], controls: usize) -> Option<(f64, f64)> {
    let (lo, hi) = p.admissible().ok()?;
    let set = Linspace::new(lo, hi, controls);
    let dt = p.view.step.dt_s;
    let q = p.capacity_as();
    let cached = p.cached_factors(set.n, lo, hi);
    let mut best: Option<(f64, f64)> = None;
    for j in 0..set.len() {
        let i = set.get(j);
        let fb = match cached {
            Some(a) => p.fuel_and_battery_cached(i, a[j]),
            None => p.fuel_and_battery(i),
        };
        let Some((m, ib)) = fb else { continue };
        let v = m * dt + interp(grid, next, p.soc - ib * dt / q);
        if best.is_none_or(|(_, b)| v < b) {
            best = Some((i, v));
        }
    }
    best
}

impl Dp1 {
    /// Optimal cost-to-go from `soc` at step 0, kg (terminal cost included).
    pub fn cost_at_start(&self, soc: f64) -> f64 {
        interp(&self.grid, &self.cost[..self.points], soc)
    }

    /// The policy that follows the tables.
    pub fn policy(&self) -> DpPolicy<'_> {
        DpPolicy { dp: self }
    }
}

/// The forward pass of DP1 as a controller.
#[derive(Clone, Copy, Debug)]
pub struct DpPolicy<'a> {
    dp: &'a Dp1,
}

impl Controller1 for DpPolicy<'_> {
    fn decide(&mut self, p: &Point1) -> Result<Decision1, Infeasible> {
        let n = self.dp.points;
        let next = &self.dp.cost[(p.k + 1) * n..(p.k + 2) * n];
        match best_control(p, &self.dp.grid, next, self.dp.controls) {
            Some((i, _)) => Ok(Decision1 {
                i_alt: i,
                ..Default::default()
            }),
            None => Err(p.admissible().err().unwrap_or(Infeasible::Soc {
                soc: p.soc,
                min: self.dp.grid.lo,
                max: self.dp.grid.hi,
            })),
        }
    }
}
