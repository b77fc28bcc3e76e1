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
//! **Forward pass.** [`DpPolicy`] is a [`SingleController`]: at the actual SOC it minimises the
//! same stage cost plus interpolated cost-to-go, so the trajectory is simulated by the same
//! forward simulation as every other strategy. The state grid is swept in parallel
//! (rayon); each state is computed independently, so the result does not depend on the
//! number of threads.

use crate::case1::single::Single;
use crate::case1::SingleNet;
use crate::case1::{SingleController, SingleDecision, SingleFlows};
use crate::dp_layers::{sweep, Backward, Layers, Segment, WHOLE_TABLE_BYTES};
use crate::dp_stop::{
    backward_value, choose, engine_states, fill_running_only, sub_layer, Engine, Restarted, ENGINES,
};
use crate::flows::Infeasible;
use crate::hamiltonian::lambda_from_s;
use crate::kernel::scan_first_min;
use crate::minimiser::Linspace;
use emsopt_controller::start_stop::{EngineMode, StopChoice};

use crate::dp_layers::{interp, interp_each, positive, INFEASIBLE_KG};

/// Settings of DP1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DpSettings {
    /// SOC grid points (≥ 3).
    pub soc_points: usize,
    /// Half-width of the SOC band around SOC(0), fraction of SOC (clipped to the battery
    /// limits).
    pub band: f64,
    /// Candidate alternator currents per step, both bounds included.
    pub control_points: usize,
    /// Largest equivalence factor the terminal cost is stiff against.
    pub s_max: f64,
    /// Largest end-point shift that factor may cause, fraction of SOC.
    pub end_tolerance: f64,
}

impl DpSettings {
    /// Checks the settings.
    pub fn validate(&self) -> crate::Result<()> {
        positive("band", self.band)?;
        positive("s_max", self.s_max)?;
        positive("end_tolerance", self.end_tolerance)
    }
}

/// DP1's backward recursion on its grid.
#[derive(Clone, Copy, Debug)]
struct Back1<'a> {
    net: Single<'a>,
    grid: Linspace,
    controls: usize,
    kappa: f64,
    soc0: f64,
    /// Sub-layers per layer: 1, or with start-stop one per engine state
    /// ([`crate::dp_stop`]), each over the SOC grid.
    engines: usize,
}

impl Back1<'_> {
    /// Engine state `e`'s part of a layer.
    #[inline(always)]
    fn sub<'l>(&self, layer: &'l [f64], e: Engine) -> &'l [f64] {
        sub_layer(layer, e, self.engines, self.grid.len())
    }
}

impl Backward for Back1<'_> {
    fn per(&self) -> usize {
        self.engines * self.grid.len()
    }

    fn steps(&self) -> usize {
        self.net.len()
    }

    fn terminal(&self, out: &mut [f64]) {
        for sub in out.chunks_mut(self.grid.len()) {
            for (i, c) in sub.iter_mut().enumerate() {
                let d = self.grid.get(i) - self.soc0;
                *c = self.kappa * d * d;
            }
        }
    }

    fn step(&self, k: usize, next: &[f64], out: &mut [f64]) {
        let n = self.grid.len();
        if self.engines == 1 || self.net.drive.standstill(k).is_none() {
            // The engine runs, into the running state: the restarted state's values are the
            // running one's, the stopped state unreachable.
            let (run, rest) = out.split_at_mut(n);
            let into = self.sub(next, Engine::Running);
            sweep(run, |i| {
                let p = self.net.point(k, self.grid.get(i));
                best_control_fast(&p, &self.grid, into, self.controls)
                    .map_or(INFEASIBLE_KG, |(_, v)| v)
            });
            fill_running_only(run, rest);
            return;
        }
        sweep(out, |j| {
            let p = self.net.point(k, self.grid.get(j % n));
            backward_value(
                self.net.drive,
                k,
                ENGINES[j / n],
                p.view.step.dt_s,
                |e| {
                    best_control_fast(&p, &self.grid, self.sub(next, e), self.controls)
                        .map(|(_, v)| v)
                },
                |ss, st, stopped| self.net.stop_choice(k, &p, ss, st, stopped),
                |f, e| interp(&self.grid, self.sub(next, e), f.soc_next),
            )
        });
    }
}

/// The cost-to-go of a solved DP1 (kept whole or checkpointed: [`Layers`]).
#[derive(Clone, Debug)]
pub struct Dp1<'a> {
    back: Back1<'a>,
    layers: Layers,
}

impl PartialEq for Dp1<'_> {
    fn eq(&self, other: &Self) -> bool {
        self.layers == other.layers
            && self.back.grid == other.back.grid
            && self.back.controls == other.back.controls
    }
}

/// Solves DP1 backwards from the terminal cost around `soc0`.
pub fn solve_dp1<'a>(net: Single<'a>, soc0: f64, st: &DpSettings) -> crate::Result<Dp1<'a>> {
    solve_dp1_with(net, soc0, st, &crate::progress::Silent)
}

/// [`solve_dp1`], telling `progress` of every step of the backward pass.
pub fn solve_dp1_with<'a>(
    net: Single<'a>,
    soc0: f64,
    st: &DpSettings,
    progress: &dyn crate::progress::Progress,
) -> crate::Result<Dp1<'a>> {
    solve_dp1_within(net, soc0, st, progress, WHOLE_TABLE_BYTES)
}

/// [`solve_dp1_with`], keeping the cost-to-go whole only within `budget_bytes` (else
/// checkpoints, [`Layers`]): the same policy, bit for bit, either way.
pub fn solve_dp1_within<'a>(
    net: Single<'a>,
    soc0: f64,
    st: &DpSettings,
    progress: &dyn crate::progress::Progress,
    budget_bytes: usize,
) -> crate::Result<Dp1<'a>> {
    let back = Back1 {
        net,
        grid: soc_grid(&net, soc0, st.band, st.soc_points),
        controls: st.control_points,
        kappa: terminal_kappa(&net, soc0, st.s_max, st.end_tolerance),
        soc0,
        engines: engine_states(net.drive.start_stop.is_some()),
    };
    let layers = Layers::solve(&back, budget_bytes, "DP1 backward pass (steps)", progress)?;
    Ok(Dp1 { back, layers })
}

/// A DP's SOC grid: `points` even nodes over SOC(0) ± `band` (fraction of SOC), clipped to
/// the battery's limits. Settings are validated at the edge; the floors only keep a bad
/// value from dividing by 0.
pub(crate) fn soc_grid(net: &Single, soc0: f64, band: f64, points: usize) -> Linspace {
    let b = net.battery;
    let band = band.max(1e-6);
    Linspace::new(
        (soc0 - band).max(b.soc_min),
        (soc0 + band).min(b.soc_max),
        points.max(3),
    )
}

/// κ of the terminal cost `κ·(x − x0)²`, kg per unit SOC squared: stiff enough that stored
/// charge priced at the equivalence factor `s_max` moves the end point by at most
/// `end_tolerance` (fraction of SOC).
pub(crate) fn terminal_kappa(net: &Single, soc0: f64, s_max: f64, end_tolerance: f64) -> f64 {
    let b = net.battery;
    let u_oc = b.at(soc0).u_oc;
    let price = -lambda_from_s(s_max, u_oc, b.capacity_as) / net.drive.lhv_j_per_kg; // kg per unit SOC
    price / (2.0 * end_tolerance.max(1e-12))
}

crate::cpu::multiversion! {
    /// [`best_control`] in the build the processor runs best ([`crate::cpu`]).
    fn best_control_fast['a](
        p: &SingleNet<'a>,
        grid: &Linspace,
        next: &[f64],
        controls: usize,
    ) -> Option<(f64, f64)> = best_control;
}

/// The control minimising stage fuel plus cost-to-go at one step, with its value.
#[inline(always)]
fn best_control(
    p: &SingleNet,
    grid: &Linspace,
    next: &[f64],
    controls: usize,
) -> Option<(f64, f64)> {
    let (lo, hi) = p.admissible().ok()?;
    let set = Linspace::new(lo, hi, controls);
    let factors = p.factors_for(set.n, lo, hi);
    let (j, v) = match p.lean_even() {
        Some(even) => argmin1(&even, p, &set, factors, grid, next),
        None => argmin1(&p.lean(), p, &set, factors, grid, next),
    };
    (j != usize::MAX).then(|| (set.get(j), v))
}

/// [`best_control`]'s search: the index of the lowest stage fuel plus cost-to-go and its
/// value, ties keeping the first; `usize::MAX` when no candidate is admissible.
#[inline(always)]
fn argmin1<C: emsopt_controller::table::Curve>(
    lean: &emsopt_controller::case1::SingleSearchNet<C>,
    p: &SingleNet,
    set: &Linspace,
    factors: emsopt_controller::case1::TorqueFactors,
    grid: &Linspace,
    next: &[f64],
) -> (usize, f64) {
    let dt = p.view.step.dt_s;
    let q = p.capacity_as();
    scan_first_min(
        lean,
        set,
        factors,
        #[inline(always)]
        |_, cost, i_bat, v| {
            for (x, &ib) in v.iter_mut().zip(i_bat) {
                *x = p.soc - ib * dt / q;
            }
            interp_each(grid, next, v);
            for (v, &c) in v.iter_mut().zip(cost) {
                *v = if c < f64::INFINITY {
                    c * dt + *v
                } else {
                    f64::INFINITY
                };
            }
        },
    )
}

impl<'a> Dp1<'a> {
    /// Optimal cost-to-go from `soc` at step 0, kg (terminal cost included).
    pub fn cost_at_start(&self, soc: f64) -> f64 {
        let first = self.layers.kept(0).unwrap_or(&[]);
        match first.is_empty() {
            true => interp(&self.back.grid, first, soc),
            false => interp(&self.back.grid, self.back.sub(first, Engine::Running), soc),
        }
    }

    /// How the cost-to-go is kept.
    pub fn layers(&self) -> &Layers {
        &self.layers
    }

    /// The policy that follows the tables.
    pub fn policy(&self) -> DpPolicy<'_, 'a> {
        DpPolicy {
            dp: self,
            segment: Segment::default(),
            restarted: Restarted::default(),
        }
    }
}

/// The forward pass of DP1 as a controller.
#[derive(Clone, Debug)]
pub struct DpPolicy<'d, 'a> {
    dp: &'d Dp1<'a>,
    segment: Segment,
    restarted: Restarted,
}

impl SingleController for DpPolicy<'_, '_> {
    fn decide(&mut self, p: &SingleNet) -> Result<SingleDecision, Infeasible> {
        let (back, grid) = (&self.dp.back, &self.dp.back.grid);
        let into = self
            .restarted
            .running_into(crate::drive::is_standing(p.view.step));
        let next = back.sub(self.segment.layer(&self.dp.layers, back, p.k + 1), into);
        match best_control_fast(p, grid, next, back.controls) {
            // Every control leaves the state grid or breaks a limit: say so, never follow it.
            Some((_, v)) if v >= INFEASIBLE_KG => Err(Infeasible::Soc {
                soc: p.soc,
                min: grid.lo,
                max: grid.hi,
            }),
            Some((i, _)) => Ok(SingleDecision {
                i_alt: i,
                ..Default::default()
            }),
            None => Err(p.admissible().err().unwrap_or(Infeasible::Soc {
                soc: p.soc,
                min: grid.lo,
                max: grid.hi,
            })),
        }
    }

    /// The least of running, staying off and cranking by the cost to go
    /// ([`crate::dp_stop`]), as the backward pass valued them.
    fn engine_mode(
        &mut self,
        p: &SingleNet,
        c: &StopChoice<SingleFlows>,
    ) -> Result<EngineMode, Infeasible> {
        let (back, grid) = (&self.dp.back, &self.dp.back.grid);
        let next = self.segment.layer(&self.dp.layers, back, p.k + 1);
        let run = best_control_fast(p, grid, back.sub(next, Engine::Running), back.controls)
            .map(|(_, v)| v);
        let (_, mode) = choose(c, p.view.step.dt_s, run, |f, e| {
            interp(grid, back.sub(next, e), f.soc_next)
        });
        self.restarted.chose(mode);
        Ok(mode)
    }
}

/// DP1 as a strategy of a study, with the grids of each of its forms: over SOC
/// ([`solve_dp1`]), over SOC × the previous current under the alternator's rate limit
/// ([`crate::case1::dp_rate`]), over SOC × the polarisation on a polarising battery
/// ([`crate::case1::dp_polarised`]). The model decides which runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dp1Strategy {
    /// DP1 over SOC.
    pub dp: DpSettings,
    /// DP1 over SOC × the previous current.
    pub dp_rate: crate::case1::dp_rate::DpRateSettings,
    /// DP1 over SOC × the polarisation.
    pub dp_polarised: crate::case1::dp_polarised::DpPolarisedSettings,
}

/// Which DP1 a model needs.
enum Form {
    Soc,
    Rate,
    Polarised,
}

impl Dp1Strategy {
    /// Which form `model` needs, or why DP1 cannot run on it.
    fn form(model: &crate::study::Model<'_>) -> crate::Result<Form> {
        let refused = |why: &str| {
            Err(crate::Error::Refused {
                strategy: crate::strategy::Strategy::DP1,
                why: why.into(),
            })
        };
        let rate_limited = model.rate_limited();
        if model.drive.start_stop.is_some() && rate_limited {
            return refused("start-stop's engine state and the alternator's rate limit would both be states of DP1's grid; DP1 carries one of them, not both: leave alternator.rate_limit_a_per_s out, start_stop.enabled = false, or DP1 out of the run");
        }
        let polarised = model.battery.polarisation.is_some();
        match (rate_limited, polarised) {
            (true, true) => refused("DP1 carries the battery's polarisation or the alternator's rate limit as extra states, not both; leave one of them out, or DP1 out of the run"),
            (true, false) => Ok(Form::Rate),
            (false, true) => Ok(Form::Polarised),
            (false, false) => Ok(Form::Soc),
        }
    }

    /// Checks the grids of the form `model` needs against its drive, before anything is
    /// allocated; an error names the field (`dp_rate.soc_points`). A model DP1 refuses
    /// passes: its run says why.
    pub fn validate_for(&self, model: &crate::study::Model<'_>) -> crate::Result<()> {
        let steps = model.drive.len();
        match Self::form(model) {
            Ok(Form::Rate) => self
                .dp_rate
                .validate_for(steps)
                .map_err(|e| e.in_section("dp_rate")),
            Ok(Form::Polarised) => self
                .dp_polarised
                .validate_for_engines(
                    steps,
                    crate::case1::dp_polarised::active_branch_count(model.battery),
                    crate::dp_stop::engine_states(model.drive.start_stop.is_some()),
                )
                .map_err(|e| e.in_section("dp_polarised")),
            Ok(Form::Soc) | Err(_) => Ok(()),
        }
    }
}

impl crate::study::Solve for Dp1Strategy {
    fn strategy(&self) -> crate::strategy::Strategy {
        crate::strategy::Strategy::DP1
    }

    fn run(&self, ctx: &crate::study::Context<'_>) -> crate::Result<crate::study::Outcome> {
        use crate::case1::simulate::simulate_single;
        let m = &ctx.model;
        let (soc0, history) = (m.start.soc_case1, ctx.history);
        let form = Self::form(m)?;
        self.validate_for(m)?;
        let plain = Single::new(m.drive, m.battery);
        let run = match form {
            Form::Rate => {
                let dp =
                    crate::case1::dp_rate::solve_dp_rate(plain, soc0, &self.dp_rate, ctx.progress)?;
                simulate_single(plain, &mut dp.policy(), soc0, history)?
            }
            Form::Polarised => {
                let dp = crate::case1::dp_polarised::solve_dp_polarised(
                    plain,
                    soc0,
                    &self.dp_polarised,
                    ctx.progress,
                )?;
                simulate_single(plain, &mut dp.policy(), soc0, history)?
            }
            Form::Soc => {
                let n = self.dp.control_points;
                let own;
                let net = if ctx.single().has_factors(n) {
                    ctx.single()
                } else {
                    own = crate::kernel::TorqueFactorCache::within_budget(m.drive, n);
                    Single::searching(m.drive, m.battery, own.as_ref(), n)
                };
                let dp = solve_dp1_with(net, soc0, &self.dp, ctx.progress)?;
                simulate_single(net, &mut dp.policy(), soc0, history)?
            }
        };
        Ok(crate::study::Outcome {
            run: crate::study::Run::Single(run),
            detail: crate::study::Detail::None,
        })
    }
}
