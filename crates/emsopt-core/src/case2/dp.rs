//! DP2: backward dynamic programming for case study 2 over SOC × U_c, with the
//! alternator and DC/DC currents as controls; the cost-to-go is read bilinearly. The
//! terminal cost, the infeasible cost and the forward pass are DP1's ([`crate::case1::dp`]).

use crate::dp_layers::{sweep_with, Backward, Layers, Segment, WHOLE_TABLE_BYTES};
use crate::dp_stop::{
    backward_value, choose, engine_states, fill_running_only, sub_layer, Engine, Restarted, ENGINES,
};
use crate::flows::Infeasible;
use crate::hamiltonian::lambda_from_s;
use crate::kernel::CHUNK;
use crate::kernel::{AltAxis, AltScan};
use crate::minimiser::{first_min_of, Linspace, MAX_AXIS_POINTS};
use emsopt_controller::start_stop::{EngineMode, StopChoice};
use emsopt_controller::table::LastSegment;

use crate::dp_layers::{positive, INFEASIBLE_KG};

/// Settings of DP2 (case study 2: states SOC × U_c, controls I_alt × I_DC,o).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dp2Settings {
    /// SOC grid points (≥ 3).
    pub soc_points: usize,
    /// Half-width of the SOC band around SOC(0), fraction of SOC.
    pub band: f64,
    /// U_c grid points over the supercapacitor's hard limits (≥ 3).
    pub u_c_points: usize,
    /// Alternator currents per step.
    pub alt_points: usize,
    /// DC/DC output currents per step.
    pub dc_points: usize,
    /// Largest equivalence factor the terminal cost is stiff against.
    pub s_max: f64,
    /// Largest end-point shift of SOC that factor may cause, fraction of SOC.
    pub end_tolerance: f64,
    /// Largest end-point shift of U_c it may cause, V.
    pub end_tolerance_v: f64,
}

impl Dp2Settings {
    /// Checks the settings.
    pub fn validate(&self) -> crate::Result<()> {
        positive("band", self.band)?;
        positive("s_max", self.s_max)?;
        positive("end_tolerance", self.end_tolerance)?;
        positive("end_tolerance_v", self.end_tolerance_v)
    }
}

/// DP2's backward recursion on its grid (states `n_soc × n_uc`, SOC index slowest).
#[derive(Clone, Copy, Debug)]
struct Back2<'a> {
    net: crate::case2::dual::Dual<'a>,
    soc: Linspace,
    u_c: Linspace,
    settings: Dp2Settings,
    /// Terminal cost `k1·ΔSOC² + k2·ΔU_c²` around `(soc0, u_c0)`.
    k1: f64,
    k2: f64,
    soc0: f64,
    u_c0: f64,
    /// Sub-layers per layer: 1, or with start-stop one per engine state
    /// ([`crate::dp_stop`]), each over SOC × U_c.
    engines: usize,
}

impl Back2<'_> {
    /// Engine state `e`'s part of a layer.
    #[inline(always)]
    fn sub<'l>(&self, layer: &'l [f64], e: Engine) -> &'l [f64] {
        sub_layer(layer, e, self.engines, self.soc.len() * self.u_c.len())
    }
}

impl Backward for Back2<'_> {
    fn per(&self) -> usize {
        self.engines * self.soc.len() * self.u_c.len()
    }

    fn steps(&self) -> usize {
        self.net.len()
    }

    fn terminal(&self, out: &mut [f64]) {
        let nu = self.u_c.len();
        for sub in out.chunks_mut(self.soc.len() * nu) {
            for (idx, c) in sub.iter_mut().enumerate() {
                let (ds, du) = (
                    self.soc.get(idx / nu) - self.soc0,
                    self.u_c.get(idx % nu) - self.u_c0,
                );
                *c = self.k1 * ds * ds + self.k2 * du * du;
            }
        }
    }

    fn step(&self, k: usize, next: &[f64], out: &mut [f64]) {
        let nu = self.u_c.len();
        let n = self.soc.len() * nu;
        let axis = alt_axis(&self.net.drive.view(k), &self.settings);
        let (gs, gu, st) = (&self.soc, &self.u_c, &self.settings);
        if self.engines == 1 || self.net.drive.standstill(k).is_none() {
            // The engine runs, into the running state: the restarted state's values are the
            // running one's, the stopped state unreachable.
            let (run, rest) = out.split_at_mut(n);
            let into = self.sub(next, Engine::Running);
            sweep_with(run, AltScan::default, |scan, idx| {
                let p = self.net.point(k, gs.get(idx / nu), gu.get(idx % nu));
                best_control2_fast(&p, &axis, gs, gu, into, st, scan)
                    .map_or(INFEASIBLE_KG, |(_, v)| v)
            });
            fill_running_only(run, rest);
            return;
        }
        sweep_with(out, AltScan::default, |scan, j| {
            let idx = j % n;
            let p = self.net.point(k, gs.get(idx / nu), gu.get(idx % nu));
            backward_value(
                self.net.drive,
                k,
                ENGINES[j / n],
                p.view.step.dt_s,
                |e| {
                    best_control2_fast(&p, &axis, gs, gu, self.sub(next, e), st, scan)
                        .map(|(_, v)| v)
                },
                |ss, stand, stopped| self.net.stop_choice(k, &p, ss, stand, stopped),
                |f, e| interp2(gs, gu, self.sub(next, e), f.soc_next, f.u_c_next),
            )
        });
    }
}

/// The cost-to-go of a solved DP2 (kept whole or checkpointed: [`Layers`]).
#[derive(Clone, Debug)]
pub struct Dp2<'a> {
    back: Back2<'a>,
    layers: Layers,
}

impl PartialEq for Dp2<'_> {
    fn eq(&self, other: &Self) -> bool {
        self.layers == other.layers
            && self.back.soc == other.back.soc
            && self.back.u_c == other.back.u_c
            && self.back.settings == other.back.settings
    }
}

/// Bilinear `J(x, y)`; outside the grid, the nearest edge value plus the infeasible cost.
#[inline]
fn interp2(gx: &Linspace, gy: &Linspace, j: &[f64], x: f64, y: f64) -> f64 {
    AlongY::at(gy, y).interp(gx, j, x)
}

/// The `y` half of [`interp2`] on an axis `gy`, the same for every `x`: DP2 computes it once
/// per DC/DC current (the U_c after the step does not depend on the alternator).
#[derive(Clone, Copy, Debug)]
struct AlongY {
    ny: usize,
    k: usize,
    u: f64,
    inside: bool,
}

impl AlongY {
    #[inline(always)]
    fn at(gy: &Linspace, y: f64) -> Self {
        let ny = gy.len();
        let fy = (y - gy.lo) / gy.spacing();
        let k = ((fy as i64).max(0) as usize).min(ny - 2);
        AlongY {
            ny,
            k,
            u: (fy - k as f64).clamp(0.0, 1.0),
            inside: fy >= -1e-9 && fy <= (ny - 1) as f64 + 1e-9,
        }
    }

    #[inline(always)]
    fn interp(&self, gx: &Linspace, j: &[f64], x: f64) -> f64 {
        let (nx, ny, k, u) = (gx.len(), self.ny, self.k, self.u);
        let fx = (x - gx.lo) / gx.spacing();
        let inside = self.inside && fx >= -1e-9 && fx <= (nx - 1) as f64 + 1e-9;
        let i = ((fx as i64).max(0) as usize).min(nx - 2);
        let t = (fx - i as f64).clamp(0.0, 1.0);
        let a = j[i * ny + k] + u * (j[i * ny + k + 1] - j[i * ny + k]);
        let b = j[(i + 1) * ny + k] + u * (j[(i + 1) * ny + k + 1] - j[(i + 1) * ny + k]);
        let v = a + t * (b - a);
        if inside {
            v
        } else {
            v + INFEASIBLE_KG
        }
    }

    /// [`AlongY::interp`] in place: each `xs[k]` replaced by `J(xs[k], y)`, the same bits,
    /// in passes a block of [`CHUNK`] at a time as [`interp_each`]: locate (vector lanes),
    /// read the four corners (the one scalar pass), interpolate (vector lanes).
    #[inline(always)]
    fn interp_each(&self, gx: &Linspace, j: &[f64], xs: &mut [f64]) {
        let (nx, ny, k, u) = (gx.len(), self.ny, self.k, self.u);
        assert!(nx >= 2 && ny >= 2 && k <= ny - 2 && j.len() >= nx * ny);
        let (lo, h, last, top) = (gx.lo, gx.spacing(), LastSegment::of(nx), (nx - 1) as f64);
        let (mut seg, mut t, mut inside) = ([0i32; CHUNK], [0.0; CHUNK], [false; CHUNK]);
        let mut c = [[0.0; CHUNK]; 4];
        for xs in xs.chunks_mut(CHUNK) {
            let m = xs.len();
            for q in 0..m {
                let fx = (xs[q] - lo) / h;
                inside[q] = self.inside && fx >= -1e-9 && fx <= top + 1e-9;
                // `interp`'s saturating cast and clamp give the same index.
                let i = last.floor(fx);
                (seg[q], t[q]) = (i, (fx - f64::from(i)).clamp(0.0, 1.0));
            }
            for q in 0..m {
                let i = (seg[q] as usize).min(nx - 2);
                let (r0, r1) = (i * ny + k, (i + 1) * ny + k);
                #[allow(unsafe_code, reason = "unchecked reads of the four corners")]
                // SAFETY: `i ≤ nx − 2` and `k ≤ ny − 2` (`AlongY::at`), so the highest index,
                // `r1 + 1 = (i + 1)·ny + k + 1`, is at most `nx·ny − 1`, inside `j` (checked
                // above).
                unsafe {
                    (c[0][q], c[1][q], c[2][q], c[3][q]) = (
                        *j.get_unchecked(r0),
                        *j.get_unchecked(r0 + 1),
                        *j.get_unchecked(r1),
                        *j.get_unchecked(r1 + 1),
                    );
                }
            }
            for q in 0..m {
                let a = c[0][q] + u * (c[1][q] - c[0][q]);
                let b = c[2][q] + u * (c[3][q] - c[2][q]);
                let v = a + t[q] * (b - a);
                xs[q] = if inside[q] { v } else { v + INFEASIBLE_KG };
            }
        }
    }
}

/// DP2's alternator candidates at a step: `alt_points` currents over `[0, I_alt,max]`.
fn alt_axis(view: &emsopt_controller::step::StepView, st: &Dp2Settings) -> AltAxis {
    AltAxis::new(
        view,
        &Linspace::new(0.0, view.step.i_alt_max, st.alt_points),
    )
}

crate::cpu::multiversion! {
    /// [`best_control2`] in the build the processor runs best ([`crate::cpu`]).
    fn best_control2_fast['a](
        p: &crate::case2::DualNet<'a>,
        alt: &AltAxis,
        gs: &Linspace,
        gu: &Linspace,
        next: &[f64],
        st: &Dp2Settings,
        scan: &mut AltScan,
    ) -> Option<([f64; 2], f64)> = best_control2;
}

/// The control pair minimising stage fuel plus cost-to-go at one step, with its value;
/// `alt` the step's alternator candidates ([`alt_axis`]), `scan` scratch (a state reads
/// only what its own scans wrote there, so one serves a thread's states: a fresh one per
/// state would zero 6 KB each time).
#[inline(always)]
fn best_control2(
    p: &crate::case2::DualNet,
    alt: &AltAxis,
    gs: &Linspace,
    gu: &Linspace,
    next: &[f64],
    st: &Dp2Settings,
    scan: &mut AltScan,
) -> Option<([f64; 2], f64)> {
    let (dlo, dhi) = p.dc_range().ok()?;
    let dc = Linspace::new(dlo, dhi, st.dc_points);
    let (jd, ja, v) = match p.lean_even() {
        Some(even) => argmin2(&even, p, (alt, &dc), (gs, gu), next, scan),
        None => argmin2(&p.lean(), p, (alt, &dc), (gs, gu), next, scan),
    };
    (jd != usize::MAX).then(|| ([alt.i[ja], dc.get(jd)], v))
}

/// [`best_control2`]'s search: `(jd, ja, value)` of the lowest stage fuel plus cost-to-go,
/// ties keeping the first in DC/DC-outermost order; `jd = usize::MAX` when no pair is
/// admissible. `(gs, gu)`: the SOC and U_c grids of the cost-to-go `next`.
#[inline(always)]
fn argmin2<C: emsopt_controller::table::Curve>(
    lean: &crate::case2::DualSearchNet<C>,
    p: &crate::case2::DualNet,
    (alt, dc): (&AltAxis, &Linspace),
    (gs, gu): (&Linspace, &Linspace),
    next: &[f64],
    out: &mut AltScan,
) -> (usize, usize, f64) {
    let dt = p.view.step.dt_s;
    let q = p.limits.capacity_as;
    let (mut best_v, mut best_d, mut best_a) = (f64::INFINITY, usize::MAX, 0);
    let n = alt.n.min(MAX_AXIS_POINTS);
    for jd in 0..dc.len() {
        let Some(side) = p.sc_side(dc.get(jd)) else {
            continue;
        };
        let y = AlongY::at(gu, side.u_c_next);
        lean.scan(alt, &side, out);
        let (ja, x) = first_min_of(
            n,
            #[inline(always)]
            |start, v| {
                let (fuel, stored) = (&out.fuel[start..], &out.stored[start..]);
                for (x, &stored) in v.iter_mut().zip(stored) {
                    *x = p.soc - stored * dt / q;
                }
                y.interp_each(gs, next, v);
                for (v, &fuel) in v.iter_mut().zip(fuel) {
                    *v = if fuel < f64::INFINITY {
                        fuel * dt + *v
                    } else {
                        f64::INFINITY
                    };
                }
            },
        );
        if x < best_v {
            (best_v, best_d, best_a) = (x, jd, ja);
        }
    }
    (best_d, best_a, best_v)
}

/// Solves DP2 backwards from the terminal cost around `(soc0, u_c0)`.
pub fn solve_dp2<'a>(
    net: crate::case2::dual::Dual<'a>,
    soc0: f64,
    u_c0: f64,
    st: &Dp2Settings,
) -> crate::Result<Dp2<'a>> {
    solve_dp2_with(net, soc0, u_c0, st, &crate::progress::Silent)
}

/// [`solve_dp2`], telling `progress` of every step of the backward pass.
pub fn solve_dp2_with<'a>(
    net: crate::case2::dual::Dual<'a>,
    soc0: f64,
    u_c0: f64,
    st: &Dp2Settings,
    progress: &dyn crate::progress::Progress,
) -> crate::Result<Dp2<'a>> {
    solve_dp2_within(net, soc0, u_c0, st, progress, WHOLE_TABLE_BYTES)
}

/// [`solve_dp2_with`], keeping the cost-to-go whole only within `budget_bytes` (else
/// checkpoints, [`Layers`]): the same policy, bit for bit, either way.
pub fn solve_dp2_within<'a>(
    net: crate::case2::dual::Dual<'a>,
    soc0: f64,
    u_c0: f64,
    st: &Dp2Settings,
    progress: &dyn crate::progress::Progress,
    budget_bytes: usize,
) -> crate::Result<Dp2<'a>> {
    let b = net.battery;
    let sc = net.supercap;
    let band = st.band.max(1e-6);
    let gs = Linspace::new(
        (soc0 - band).max(b.soc_min),
        (soc0 + band).min(b.soc_max),
        st.soc_points.max(3),
    );
    let gu = Linspace::new(sc.hard_min_v, sc.hard_max_v, st.u_c_points.max(3));
    let lhv = net.drive.lhv_j_per_kg;
    let price_soc = -lambda_from_s(st.s_max, b.at(soc0).u_oc, b.capacity_as) / lhv;
    let price_u = st.s_max * sc.capacitance_f * u_c0 / lhv; // kg per V
    let back = Back2 {
        net,
        soc: gs,
        u_c: gu,
        settings: *st,
        k1: price_soc / (2.0 * st.end_tolerance.max(1e-12)),
        k2: price_u / (2.0 * st.end_tolerance_v.max(1e-12)),
        soc0,
        u_c0,
        engines: engine_states(net.drive.start_stop.is_some()),
    };
    let layers = Layers::solve(&back, budget_bytes, "DP2 backward pass (steps)", progress)?;
    Ok(Dp2 { back, layers })
}

impl<'a> Dp2<'a> {
    /// Optimal cost-to-go from `(soc, u_c)` at step 0, kg.
    pub fn cost_at_start(&self, soc: f64, u_c: f64) -> f64 {
        let b = &self.back;
        let first = self.layers.kept(0).unwrap_or(&[]);
        match first.is_empty() {
            true => interp2(&b.soc, &b.u_c, first, soc, u_c),
            false => interp2(&b.soc, &b.u_c, b.sub(first, Engine::Running), soc, u_c),
        }
    }

    /// How the cost-to-go is kept.
    pub fn layers(&self) -> &Layers {
        &self.layers
    }

    /// The policy that follows the tables.
    pub fn policy(&self) -> Dp2Policy<'_, 'a> {
        Dp2Policy {
            dp: self,
            segment: Segment::default(),
            restarted: Restarted::default(),
        }
    }
}

/// The forward pass of DP2 as a controller.
#[derive(Clone, Debug)]
pub struct Dp2Policy<'d, 'a> {
    dp: &'d Dp2<'a>,
    segment: Segment,
    restarted: Restarted,
}

impl crate::case2::DualController for Dp2Policy<'_, '_> {
    fn decide(
        &mut self,
        p: &crate::case2::DualNet,
    ) -> Result<crate::case2::DualDecision, Infeasible> {
        let b = &self.dp.back;
        let into = self
            .restarted
            .running_into(crate::drive::is_standing(p.view.step));
        let next = b.sub(self.segment.layer(&self.dp.layers, b, p.k + 1), into);
        let axis = alt_axis(&p.view, &b.settings);
        let mut scan = AltScan::default();
        match best_control2_fast(p, &axis, &b.soc, &b.u_c, next, &b.settings, &mut scan) {
            Some((_, v)) if v >= INFEASIBLE_KG => Err(Infeasible::Soc {
                soc: p.soc,
                min: b.soc.lo,
                max: b.soc.hi,
            }),
            Some((u, _)) => Ok(crate::case2::DualDecision {
                i_alt: u[0],
                i_dc: u[1],
                ..Default::default()
            }),
            None => Err(p.dc_range().err().unwrap_or(Infeasible::Soc {
                soc: p.soc,
                min: b.soc.lo,
                max: b.soc.hi,
            })),
        }
    }

    /// The least of running, staying off and cranking by the cost to go
    /// ([`crate::dp_stop`]), as the backward pass valued them.
    fn engine_mode(
        &mut self,
        p: &crate::case2::DualNet,
        c: &StopChoice<crate::case2::DualFlows>,
    ) -> Result<EngineMode, Infeasible> {
        let b = &self.dp.back;
        let next = self.segment.layer(&self.dp.layers, b, p.k + 1);
        let axis = alt_axis(&p.view, &b.settings);
        let mut scan = AltScan::default();
        let into = b.sub(next, Engine::Running);
        let run = best_control2_fast(p, &axis, &b.soc, &b.u_c, into, &b.settings, &mut scan)
            .map(|(_, v)| v);
        let (_, mode) = choose(c, p.view.step.dt_s, run, |f, e| {
            interp2(&b.soc, &b.u_c, b.sub(next, e), f.soc_next, f.u_c_next)
        });
        self.restarted.chose(mode);
        Ok(mode)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use emsopt_controller::minimiser::Linspace;

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(1000))]
        /// DP2's bilinear look-up a chunk at a time gives each look-up's bits, at U_c inside,
        /// at and beyond the U_c grid too.
        #[test]
        fn along_y_interp_each_is_interp_for_each_point(
            xs in proptest::collection::vec(
                proptest::prop_oneof![
                    0.55f64..0.85,
                    proptest::strategy::Just(0.6),
                    proptest::strategy::Just(0.8 + 1e-12),
                    proptest::strategy::Just(f64::NAN),
                ],
                0..80,
            ),
            y in proptest::prop_oneof![9.0f64..17.0, proptest::strategy::Just(16.0)],
            points in 2usize..7,
        ) {
            let (gx, gy) = (Linspace::new(0.6, 0.8, points), Linspace::new(10.0, 16.0, 4));
            let j: Vec<f64> = (0..gx.len() * gy.len()).map(|i| (i as f64 * 0.37).cos()).collect();
            let along = AlongY::at(&gy, y);
            let mut each = xs.clone();
            along.interp_each(&gx, &j, &mut each);
            for (&x, &v) in xs.iter().zip(&each) {
                let one = interp2(&gx, &gy, &j, x, y);
                proptest::prop_assert_eq!(v.to_bits(), one.to_bits(), "x = {}, y = {}", x, y);
            }
        }
    }
}

/// DP2 as a strategy of a study, with its grids.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dp2Strategy(pub Dp2Settings);

impl crate::study::Solve for Dp2Strategy {
    fn strategy(&self) -> crate::strategy::Strategy {
        crate::strategy::Strategy::DP2
    }

    fn run(&self, ctx: &crate::study::Context<'_>) -> crate::Result<crate::study::Outcome> {
        let m = &ctx.model;
        let refused = |why: &str| {
            Err(crate::Error::Refused {
                strategy: crate::strategy::Strategy::DP2,
                why: why.into(),
            })
        };
        if m.battery.polarisation.is_some() {
            return refused("DP2 does not carry the battery's polarisation (SOC × U_c × two branches would be a 4-D grid), so it is no reference on this plant; docs/model.md measures DP over the polarisation. Leave battery.polarisation.enabled off for DP2, or DP2 out of the run");
        }
        if m.rate_limited() {
            return refused("DP2 does not model the alternator's rate limit (its current would be a third state; DP1 does, over SOC × current); leave alternator.current_rate_limit_a_per_s out, or DP2 out of the run");
        }
        let (net, soc0, u_c0) = (ctx.dual(), m.start.soc_case2, m.start.u_c_v);
        let dp = solve_dp2_with(net, soc0, u_c0, &self.0, ctx.progress)?;
        let run =
            crate::case2::simulate::simulate_dual(net, &mut dp.policy(), soc0, u_c0, ctx.history)?;
        Ok(crate::study::Outcome {
            run: crate::study::Run::Dual(run),
            detail: crate::study::Detail::None,
        })
    }
}
