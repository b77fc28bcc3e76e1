//! DP1 with the battery's polarisation as states: the global reference of case study 1 on a
//! polarising battery (`[battery.polarisation]`). The branches' voltages `U_j` are fast
//! states that the charge a regulated bus lets in depends on, so DP over SOC alone is no
//! reference there (docs/model.md, "The polarisation as a state").
//!
//! States: SOC on an even grid around SOC(0) × each active branch's voltage on an even grid
//! over the range the drive can reach ([`DpPolarised`]'s axes, below). Controls: an even grid
//! of alternator currents over each state's admissible interval, both bounds included; the
//! regulator's lower edge is a mask on it, as in every search. Each candidate is the plant
//! itself ([`SingleNet`]'s lean form: its fuel rate and stored charge, bit for bit those of
//! `evaluate`), its next state `(SOC − I_stored·Δt/Q, U_j·e_j + R_j·I·(1 − e_j))`; the cost
//! to go is trilinear between the nodes, and outside the grid the edge value plus the
//! infeasible cost (as DP1):
//!
//! `J_k(x, U) = min_u [ ṁ(u)·Δt + J_{k+1}(x', U') ]`, `J_N = κ·(x − x0)²` (DP1's terminal cost).
//!
//! The axes. Upper end of branch `j`: its voltage along the drive with the alternator off
//! (the strongest discharge at every step; a branch's next voltage rises with both its
//! present voltage and the current, so no trajectory goes higher). Lower end, on a regulated
//! bus: the end of a charging step keeps `U_oc − R_0·I − Σ U_j ≤ U_max`, so
//! `Σ U_j ≥ U_oc,min − U_max` and one branch alone lies above that less the other's upper end;
//! on an unregulated bus, the drive with the alternator at its admissible top, padded by a
//! quarter of the range. A forward pass that meets an axis's end says so in its cost (it is
//! outside the grid, infeasible), not silently.
//!
//! The table is `(N+1)·n_soc·Π n_j` values, bounded by [`DpPolarisedSettings::validate_for`]
//! before anything is allocated.

use crate::battery::BRANCHES;
use crate::case1::dp_rate::MAX_TABLE_BYTES;
use crate::case1::single::Single;
use crate::case1::{SingleController, SingleDecision, SingleFlows, SingleNet};
use crate::dp_layers::INFEASIBLE_KG;
use crate::dp_stop::{
    backward_value, choose, engine_states, sub_layer, Engine, Restarted, ENGINES, UNREACHABLE_KG,
};
use crate::flows::Infeasible;
use crate::minimiser::Linspace;
use emsopt_controller::start_stop::{EngineMode, StopChoice};
use rayon::prelude::*;

/// Most evaluations of the plant a DP over the polarisation may take (about 150 ns each on
/// one core: 1e10 is about 25 min).
pub const MAX_EVALUATIONS: f64 = 1e10;

/// Settings of DP1 over SOC × the polarisation (`[strategies.dp_polarised]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DpPolarisedSettings {
    /// SOC grid points (≥ 3).
    pub soc_points: usize,
    /// Half-width of the SOC band around SOC(0), fraction of SOC (clipped to the battery
    /// limits).
    pub band: f64,
    /// Grid points per active polarisation branch (≥ 3).
    pub polarisation_points: usize,
    /// Candidate alternator currents per state, both bounds included (≥ 2).
    pub control_points: usize,
    /// Largest equivalence factor the terminal cost is stiff against.
    pub s_max: f64,
    /// Largest end-point shift that factor may cause, fraction of SOC.
    pub end_tolerance: f64,
}

impl DpPolarisedSettings {
    /// Checks the settings for a drive of `steps` steps with `branches` active branches,
    /// before anything is allocated.
    pub fn validate_for(&self, steps: usize, branches: usize) -> crate::Result<()> {
        self.validate_for_engines(steps, branches, 1)
    }

    /// [`DpPolarisedSettings::validate_for`] with `engines` sub-layers per layer (3 with
    /// start-stop, [`crate::dp_stop`]).
    pub fn validate_for_engines(
        &self,
        steps: usize,
        branches: usize,
        engines: usize,
    ) -> crate::Result<()> {
        for (name, v) in [
            ("band", self.band),
            ("s_max", self.s_max),
            ("end_tolerance", self.end_tolerance),
        ] {
            crate::dp_layers::positive(name, v)?;
        }
        for (name, v, min) in [
            ("soc_points", self.soc_points, 3),
            ("polarisation_points", self.polarisation_points, 3),
            ("control_points", self.control_points, 2),
        ] {
            if v < min {
                return Err(crate::Error::Parameter {
                    name: name.into(),
                    value: v as f64,
                    problem: format!("must be at least {min}"),
                });
            }
        }
        let mut bytes = (steps as u64 + 1)
            .saturating_mul(engines as u64)
            .saturating_mul(self.soc_points as u64)
            .saturating_mul(8);
        for _ in 0..branches {
            bytes = bytes.saturating_mul(self.polarisation_points as u64);
        }
        if bytes > MAX_TABLE_BYTES {
            return Err(crate::Error::Parameter {
                name: "soc_points × polarisation_points per branch".into(),
                value: self.soc_points as f64 * (self.polarisation_points as f64).powi(branches as i32),
                problem: format!(
                    "the cost-to-go table would take {:.1} GiB for {} steps, {} branches and {} engine state(s) (at most {} GiB); lower soc_points or polarisation_points",
                    bytes as f64 / (1u64 << 30) as f64,
                    steps,
                    branches,
                    engines,
                    MAX_TABLE_BYTES >> 30
                ),
            });
        }
        let mut evaluations =
            steps as f64 * engines as f64 * self.soc_points as f64 * self.control_points as f64;
        for _ in 0..branches {
            evaluations *= self.polarisation_points as f64;
        }
        if evaluations > MAX_EVALUATIONS {
            return Err(crate::Error::Parameter {
                name: "soc_points × polarisation_points per branch × control_points".into(),
                value: evaluations,
                problem: format!(
                    "{evaluations:.2e} evaluations of the plant for {steps} steps, about {:.0} min on one core (at most {MAX_EVALUATIONS:.0e}, about 25 min); use a coarser grid",
                    evaluations * 150e-9 / 60.0
                ),
            });
        }
        Ok(())
    }
}

/// The branches a battery's polarisation really has: those with a resistance.
pub fn active_branches(battery: &crate::battery::Battery) -> [bool; BRANCHES] {
    let mut on = [false; BRANCHES];
    if let Some(p) = &battery.polarisation {
        for (o, b) in on.iter_mut().zip(&p.branches) {
            *o = b.r_charge_ohm > 0.0 || b.r_discharge_ohm > 0.0;
        }
    }
    on
}

/// How many of [`active_branches`] there are: the grid's extra dimensions.
pub fn active_branch_count(battery: &crate::battery::Battery) -> usize {
    active_branches(battery).iter().filter(|&&b| b).count()
}

/// The cost-to-go tables of a solved DP1 over SOC × the polarisation.
#[derive(Clone, Debug, PartialEq)]
pub struct DpPolarised {
    soc: Linspace,
    /// Each branch's voltage grid, V (one node at 0 for a branch that is not there).
    pol: [Linspace; BRANCHES],
    controls: usize,
    charge_efficiency: f64,
    /// Sub-layers per layer: 1, or with start-stop one per engine state
    /// ([`crate::dp_stop`]).
    engines: usize,
    /// `J_k(e, soc_i, U_a, U_b)` at `[(((k·E + e)·n_soc + i)·n_a + a)·n_b + b]`, k = 0..=N,
    /// `E` = `engines`.
    cost: Vec<f64>,
}

/// The voltage grids of the branches over the drive (module docs: the axes).
pub fn polarisation_axes(
    net: &Single,
    soc0: f64,
    soc: &Linspace,
    points: usize,
) -> [Linspace; BRANCHES] {
    let on = active_branches(net.battery);
    let steps = net.len();
    let eta = net.battery.charge_efficiency;
    let q = net.battery.capacity_as;
    // The drive with a fixed rule: the branches' voltages along it. With start-stop, the
    // upper ends also hold a restart's: a stopped step draws the loads as a running one with
    // the alternator off, and a crank adds its mean current at most once a standstill,
    // whose rise `R_j·ΔI·(1 − e_j)` decays by `e_j` a step after it (the branches are linear
    // in the current), so `carry` holds the past standstills' cranks at their latest.
    let along = |top: bool| {
        let (mut x, mut u) = (soc0, [0.0; BRANCHES]);
        let (mut lo, mut hi) = ([0f64; BRANCHES], [0f64; BRANCHES]);
        let mut carry = [0f64; BRANCHES];
        for k in 0..steps {
            let p = net.point_at(k, x, u);
            for (c, b) in carry.iter_mut().zip(p.bat.pol.branches) {
                *c *= b.decay;
            }
            let i_alt = if top {
                p.admissible().map_or(0.0, |(_, h)| h)
            } else {
                0.0
            };
            let Some((_, i_stored)) = p.lean().fuel_and_charge(i_alt) else {
                continue;
            };
            let i_bat = if i_stored < 0.0 {
                i_stored / eta
            } else {
                i_stored
            };
            u = p.bat.pol.end(i_bat);
            x = (x - i_stored * p.view.step.dt_s / q).clamp(soc.lo, soc.hi);
            let (mut crank, mut launch) = ([0f64; BRANCHES], false);
            if let (false, Some((ss, st))) = (top, net.drive.may_stop(k, false)) {
                let di = ss.crank_current_a * ss.crank_duration_s / p.view.step.dt_s;
                let cranked = p.bat.pol.end(i_bat + di);
                for j in 0..BRANCHES {
                    crank[j] = (cranked[j] - u[j]).max(0.0);
                }
                launch = st.launch;
            }
            for j in 0..BRANCHES {
                lo[j] = lo[j].min(u[j]);
                hi[j] = hi[j].max(u[j] + carry[j] + crank[j]);
                if launch {
                    carry[j] += crank[j];
                }
            }
        }
        (lo, hi)
    };
    let (_, upper) = along(false);
    let u_max = net.drive.bus_max_v;
    let lower: [f64; BRANCHES] = if u_max.is_finite() {
        let u_oc_min = net.battery.at(soc.lo).u_oc.min(net.battery.at(soc.hi).u_oc);
        let total = (u_oc_min - u_max).min(0.0);
        core::array::from_fn(|j| {
            let others: f64 = (0..BRANCHES)
                .filter(|&o| o != j)
                .map(|o| upper[o].max(0.0))
                .sum();
            total - others
        })
    } else {
        let (lo, _) = along(true);
        core::array::from_fn(|j| lo[j] - 0.25 * (upper[j] - lo[j]))
    };
    core::array::from_fn(|j| {
        if on[j] {
            let pad = 0.02 * (upper[j] - lower[j]) + 1e-3;
            Linspace::new(lower[j] - pad, upper[j] + pad, points)
        } else {
            Linspace::new(0.0, 0.0, 1)
        }
    })
}

/// Segment and fraction of `x` on `g`, held to the grid, and whether `x` lies on it.
#[inline(always)]
pub fn locate(g: &Linspace, x: f64) -> (usize, f64, bool) {
    let n = g.len();
    if n < 2 {
        return (0, 0.0, (x - g.lo).abs() <= 1e-9);
    }
    let f = (x - g.lo) / g.spacing();
    let inside = f >= -1e-9 && f <= (n - 1) as f64 + 1e-9;
    let f = f.clamp(0.0, (n - 1) as f64);
    let i = (f as usize).min(n - 2);
    (i, f - i as f64, inside)
}

impl DpPolarised {
    fn per_layer(&self) -> usize {
        self.soc.len() * self.pol[0].len() * self.pol[1].len()
    }

    /// The cost to go at step `k` in engine state `e`.
    #[inline(always)]
    fn sub(&self, k: usize, e: Engine) -> &[f64] {
        let big = self.engines * self.per_layer();
        sub_layer(&self.cost[k * big..], e, self.engines, self.per_layer())
    }

    /// `J` of layer `j` at `(x, u)`, trilinear; off the grid, the held value plus the
    /// infeasible cost.
    #[inline(always)]
    fn interp(&self, j: &[f64], x: f64, u: [f64; BRANCHES]) -> f64 {
        let (na, nb) = (self.pol[0].len(), self.pol[1].len());
        let (i, ti, in0) = locate(&self.soc, x);
        let (a, ta, in1) = locate(&self.pol[0], u[0]);
        let (b, tb, in2) = locate(&self.pol[1], u[1]);
        let mut v = 0.0;
        for c in 0..8usize {
            let (di, da, db) = (c & 1, (c >> 1) & 1, (c >> 2) & 1);
            let w = (if di == 1 { ti } else { 1.0 - ti })
                * (if da == 1 { ta } else { 1.0 - ta })
                * (if db == 1 { tb } else { 1.0 - tb });
            if w != 0.0 {
                v += w * j[((i + di) * na + a + da) * nb + b + db];
            }
        }
        if in0 && in1 && in2 {
            v
        } else {
            INFEASIBLE_KG + v
        }
    }

    /// The best of `controls` even currents over `p`'s admissible interval against the cost
    /// to go `next`: `(current, value)`; `None` when no current is admissible.
    #[inline]
    fn best(&self, p: &SingleNet, next: &[f64]) -> Option<(f64, f64)> {
        let (lo, hi) = p.admissible().ok()?;
        let lean = p.lean();
        let dt = p.view.step.dt_s;
        let q = p.capacity_as();
        let n = self.controls;
        let mut best: Option<(f64, f64)> = None;
        for c in 0..n {
            let u = if c + 1 == n {
                hi
            } else {
                lo + (hi - lo) * c as f64 / (n - 1) as f64
            };
            let Some((m, i_stored)) = lean.fuel_and_charge(u) else {
                continue;
            };
            let i_bat = if i_stored < 0.0 {
                i_stored / self.charge_efficiency
            } else {
                i_stored
            };
            let v = m * dt + self.interp(next, p.soc - i_stored * dt / q, p.bat.pol.end(i_bat));
            if best.is_none_or(|b| v < b.1) {
                best = Some((u, v));
            }
        }
        best
    }

    /// Optimal cost-to-go from `soc` with the branches at rest at step 0, kg.
    pub fn cost_at_start(&self, soc: f64) -> f64 {
        self.interp(self.sub(0, Engine::Running), soc, [0.0; BRANCHES])
    }

    /// The branches' voltage grids, V.
    pub fn polarisation_grids(&self) -> [Linspace; BRANCHES] {
        self.pol
    }

    /// The policy that follows the tables.
    pub fn policy(&self) -> DpPolarisedPolicy<'_> {
        DpPolarisedPolicy {
            dp: self,
            restarted: Restarted::default(),
        }
    }
}

/// Solves DP1 over SOC × the polarisation backwards from DP1's terminal cost around
/// `soc0`. The settings must have passed [`DpPolarisedSettings::validate_for`] with the
/// [`active_branch_count`].
pub fn solve_dp_polarised(
    net: Single,
    soc0: f64,
    st: &DpPolarisedSettings,
    progress: &dyn crate::progress::Progress,
) -> crate::Result<DpPolarised> {
    let soc = crate::case1::dp::soc_grid(&net, soc0, st.band, st.soc_points);
    let pol = polarisation_axes(&net, soc0, &soc, st.polarisation_points);
    let steps = net.len();
    let kappa = crate::case1::dp::terminal_kappa(&net, soc0, st.s_max, st.end_tolerance);
    let engines = engine_states(net.drive.start_stop.is_some());
    let mut dp = DpPolarised {
        soc,
        pol,
        controls: st.control_points,
        charge_efficiency: net.battery.charge_efficiency,
        engines,
        cost: Vec::new(),
    };
    let (na, nb) = (pol[0].len(), pol[1].len());
    let layer = dp.per_layer();
    let big = engines * layer;
    let mut cost = vec![0.0; (steps + 1) * big];
    for sub in cost[steps * big..].chunks_mut(layer) {
        for (i, block) in sub.chunks_mut(na * nb).enumerate() {
            let d = soc.get(i) - soc0;
            block.fill(kappa * d * d);
        }
    }
    progress.start(
        "DP1 with the polarisation as states, backward pass (steps)",
        steps as u64,
    );
    for k in (0..steps).rev() {
        let (head, tail) = cost.split_at_mut((k + 1) * big);
        let next = &tail[..big];
        let this = &dp;
        let next_of = |e: Engine| sub_layer(next, e, engines, layer);
        let here = &mut head[k * big..];
        if engines == 1 || net.drive.standstill(k).is_none() {
            // The engine runs, into the running state (a restart is forgotten once the car
            // moves): the restarted state's values are the running one's, the stopped state
            // unreachable.
            let (run, rest) = here.split_at_mut(layer);
            let into = next_of(Engine::Running);
            run.par_chunks_mut(nb).enumerate().for_each(|(r, row)| {
                let (i, a) = (r / na, r % na);
                for (b, out) in row.iter_mut().enumerate() {
                    let p = net.point_at(k, soc.get(i), [pol[0].get(a), pol[1].get(b)]);
                    *out = this.best(&p, into).map_or(UNREACHABLE_KG, |b| b.1);
                }
            });
            if engines > 1 {
                let (stopped, cranked) = rest.split_at_mut(layer);
                stopped.fill(UNREACHABLE_KG);
                cranked.copy_from_slice(run);
            }
        } else {
            here.par_chunks_mut(nb).enumerate().for_each(|(r, row)| {
                let (e, r) = (ENGINES[r / (layer / nb)], r % (layer / nb));
                let (i, a) = (r / na, r % na);
                for (b, out) in row.iter_mut().enumerate() {
                    let p = net.point_at(k, soc.get(i), [pol[0].get(a), pol[1].get(b)]);
                    *out = backward_value(
                        net.drive,
                        k,
                        e,
                        p.view.step.dt_s,
                        |into| this.best(&p, next_of(into)).map(|b| b.1),
                        |ss, st, stopped| net.stop_choice(k, &p, ss, st, stopped),
                        |f, into| this.interp(next_of(into), f.soc_next, f.u_p_next),
                    );
                }
            });
        }
        progress.advance(1);
        if progress.cancelled() {
            progress.finish();
            return Err(crate::Error::Cancelled);
        }
    }
    progress.finish();
    dp.cost = cost;
    Ok(dp)
}

/// The forward pass as a controller: at the actual SOC and polarisation (the simulation's
/// state) it minimises stage fuel plus the next step's interpolated cost-to-go over the same
/// candidates as the backward pass.
#[derive(Clone, Copy, Debug)]
pub struct DpPolarisedPolicy<'a> {
    dp: &'a DpPolarised,
    restarted: Restarted,
}

impl SingleController for DpPolarisedPolicy<'_> {
    fn decide(&mut self, p: &SingleNet) -> Result<SingleDecision, Infeasible> {
        let dp = self.dp;
        let into = self
            .restarted
            .running_into(crate::drive::is_standing(p.view.step));
        let next = dp.sub(p.k + 1, into);
        p.admissible()?;
        match dp.best(p, next) {
            Some((u, v)) if v < INFEASIBLE_KG => Ok(SingleDecision {
                i_alt: u,
                ..Default::default()
            }),
            _ => Err(Infeasible::Soc {
                soc: p.soc,
                min: dp.soc.lo,
                max: dp.soc.hi,
            }),
        }
    }

    /// The least of running, staying off and cranking by the cost to go
    /// ([`crate::dp_stop`]), as the backward pass valued them.
    fn engine_mode(
        &mut self,
        p: &SingleNet,
        c: &StopChoice<SingleFlows>,
    ) -> Result<EngineMode, Infeasible> {
        let dp = self.dp;
        let k = p.k + 1;
        let run = dp.best(p, dp.sub(k, Engine::Running)).map(|b| b.1);
        let (_, mode) = choose(c, p.view.step.dt_s, run, |f, into| {
            dp.interp(dp.sub(k, into), f.soc_next, f.u_p_next)
        });
        self.restarted.chose(mode);
        Ok(mode)
    }
}
