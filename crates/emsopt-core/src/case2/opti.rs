//! OPTI2: the offline PMP optimum of case study 2, which the paper left unsolved: s1 for
//! ΔSOC = 0 by an outer shooting, and the supercapacitor's price s2 piecewise between the
//! points where U_c touches a limit, each piece shot for its end voltage.

use crate::case1::opti::{solve_opti1, Opti1Settings};
use crate::case1::single::Single;
use crate::error::Result;
use crate::hamiltonian::lambda_from_s;
use crate::minimiser::SearchGrid;
use crate::shooting::{shoot_aimed, shoot_safeguarded, Aim, Outcome, ShootingSettings};
use serde::{Deserialize, Serialize};

/// Settings of OPTI2.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Opti2Settings {
    /// 2-D search grid.
    pub grid: crate::minimiser::DualSearchGrid,
    /// Penalty weight λd, W/V² (fixed).
    pub lambda_d: f64,
    /// Outer shooting on s1 for ΔSOC; tolerance on SOC as a fraction.
    pub battery: ShootingSettings,
    /// Inner shooting on each piece's s2 for U_c at its end; tolerance in V.
    pub supercap: ShootingSettings,
    /// When > 0: the s1 search starts in `s1 ± this` around case study 1's optimum on the
    /// same drive and battery (a cheap relaxation: the eSC drawn from the battery), instead
    /// of `battery.initial_bracket`, which stays the fallback if that solve fails.
    pub s1_warm_half_width: f64,
    /// Aimed searches (off by default): the s1 search starts at case study 1's optimum
    /// (with a warm start) and steps by secants, and each piece's s2 search starts at its
    /// price in the previous s1 trial and steps along that search's last slope
    /// ([`shoot_aimed`]); off: brackets (± `s1_warm_half_width` and ± 0.002 around the
    /// same starts) expanded, then Illinois. The same optimum within the tolerances; fewer
    /// passes on the default scenario, but where a secant step lands on a plan that cannot
    /// be driven, the bracketed searches run after it from the start (then slower).
    #[serde(default)]
    pub aim: bool,
}

/// Case study 1's s1 on the drive and battery of `net`, as a first guess for OPTI2.
fn case1_guess(net: crate::case2::dual::Dual, soc0: f64, st: &Opti2Settings) -> Option<f64> {
    let settings = Opti1Settings {
        grid: SearchGrid::default(),
        shooting: st.battery,
        // OPTI2's pieces start around this guess: the shooting's, as OPTI2 was tuned with.
        envelope_passes: 0,
    };
    solve_opti1(Single::new(net.drive, net.battery), soc0, &settings)
        .ok()
        .map(|o| o.s1)
}

/// The OPTI2 solution.
#[derive(Clone, Debug, PartialEq)]
pub struct Opti2 {
    /// The chosen run, with history.
    pub run: crate::case2::simulate::DualRun,
    /// λ1, J.
    pub lambda1: f64,
    /// λ2(0), J/V.
    pub lambda2_0: f64,
    /// s1 and s2(0).
    pub s: (f64, f64),
    /// The supercapacitor's equivalence factor on the last step, `−λ2/(C_sc·U_c(T))`: the
    /// marginal fuel price of a joule left in it at the end (λ2(T) is the multiplier of
    /// the end condition on U_c), what a net change of its energy is corrected at. NaN
    /// when the run has no steps.
    pub s2_end: f64,
    /// Full passes of the cycle used.
    pub iterations: usize,
    /// Whether both tolerances were met (else the closest run found is reported).
    pub converged: bool,
    /// First step of each piece with its own λ2 (0 first).
    pub segments: Vec<usize>,
}

/// What OPTI2 reports beyond its run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Opti2Detail {
    /// λ1, J.
    pub lambda1_j: f64,
    /// s1, –.
    pub s1: f64,
    /// Full passes of the cycle used.
    pub iterations: usize,
    /// Whether both tolerances were met.
    pub converged: bool,
    /// [`Opti2::s2_end`].
    pub s2_end: f64,
}

/// OPTI2 as a strategy of a study, with its settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Opti2Strategy(pub Opti2Settings);

impl crate::study::Solve for Opti2Strategy {
    fn strategy(&self) -> crate::strategy::Strategy {
        crate::strategy::Strategy::OPTI2
    }

    fn run(&self, ctx: &crate::study::Context<'_>) -> Result<crate::study::Outcome> {
        let start = ctx.model.start;
        let o = solve_opti2_with(
            ctx.dual(),
            start.soc_case2,
            start.u_c_v,
            &self.0,
            ctx.progress,
        )?;
        Ok(crate::study::Outcome {
            run: crate::study::Run::Dual(o.run),
            detail: crate::study::Detail::Opti2(Opti2Detail {
                lambda1_j: o.lambda1,
                s1: o.s.0,
                iterations: o.iterations,
                converged: o.converged,
                s2_end: o.s2_end,
            }),
        })
    }
}

/// The PMP2 controller for `(s1, s2(0))`.
pub fn dual_pmp_for(
    net: &crate::case2::dual::Dual,
    soc0: f64,
    u_c0: f64,
    s: (f64, f64),
    st: &Opti2Settings,
) -> crate::case2::DualPmp {
    let u_oc = net.battery.at(soc0).u_oc;
    crate::case2::DualPmp {
        costates: crate::hamiltonian::Costates {
            lambda1: lambda_from_s(s.0, u_oc, net.battery.capacity_as),
            lambda2: -s.1 * u_c0 * net.supercap.capacitance_f,
            lambda_d: st.lambda_d,
        },
        s,
        grid: st.grid,
    }
}

/// PMP2 whose λ2 restarts at given steps. Between restarts λ2 follows its dynamics (44);
/// a restart is the jump of the co-state where a state constraint starts to bind.
#[derive(Clone, Debug)]
pub struct DualPmpSegments {
    /// The controller.
    pub pmp: crate::case2::DualPmp,
    /// `(first step, λ2 there)`, by increasing step.
    pub starts: Vec<(usize, f64)>,
    next: usize,
}

impl DualPmpSegments {
    /// A controller following `starts` (sorted by step).
    pub fn new(pmp: crate::case2::DualPmp, starts: Vec<(usize, f64)>) -> Self {
        DualPmpSegments {
            pmp,
            starts,
            next: 0,
        }
    }
}

impl crate::case2::DualController for DualPmpSegments {
    #[inline(always)]
    fn decide(
        &mut self,
        p: &crate::case2::DualNet,
    ) -> std::result::Result<crate::case2::DualDecision, crate::flows::Infeasible> {
        while self.next < self.starts.len() && self.starts[self.next].0 <= p.k {
            self.pmp.costates.lambda2 = self.starts[self.next].1;
            self.next += 1;
        }
        self.pmp.decide(p)
    }

    fn advance(&mut self, p: &crate::case2::DualNet, f: &crate::case2::DualFlows, dt: f64) {
        self.pmp.advance(p, f, dt);
    }

    fn engine_mode(
        &mut self,
        p: &crate::case2::DualNet,
        c: &emsopt_controller::start_stop::StopChoice<crate::case2::DualFlows>,
    ) -> std::result::Result<emsopt_controller::start_stop::EngineMode, crate::flows::Infeasible>
    {
        // A restart of λ2 at this step applies to the stop decision too.
        while self.next < self.starts.len() && self.starts[self.next].0 <= p.k {
            self.pmp.costates.lambda2 = self.starts[self.next].1;
            self.next += 1;
        }
        self.pmp.engine_mode(p, c)
    }
}

/// The state a piece of the cycle starts from (SOC, U_c, the previous step's alternator
/// current, the polarisation, the engine's start-stop state).
type State = crate::case2::simulate::DualState;

/// What one trial of a segment gave: the end state, or the step where the supercapacitor
/// ran dry.
#[derive(Clone, Copy, Debug)]
enum Trial {
    Ran(State),
    Dry(usize),
}

/// A λ2 plan over a stretch of the cycle: `(first step, λ2 there)` per piece, U_c (V) at
/// each piece's first step, whether every piece converged, and the state it ends in
/// (`None`: not known, or it runs dry).
struct Plan {
    starts: Vec<(usize, f64)>,
    u_c: Vec<f64>,
    /// Per piece, the slope of U_c at its end against its s2 where its search ended, V
    /// (NaN: not known).
    slopes: Vec<f64>,
    converged: bool,
    end: Option<State>,
}

/// `(first step, s2 there, the slope of U_c at the end against s2 where its search ended)`
/// per piece of a plan.
type Prices = Vec<(usize, f64, f64)>;

/// Most nested splits of the cycle into constrained segments.
const MAX_SPLITS: usize = 40;

/// Half-width of the s2 bracket around a piece's price from the previous s1 trial (the
/// aimed search's longest first step).
const WARM_HALF_WIDTH: f64 = 0.002;

/// PMP2 at λ1 (`s1`) following the λ2 plan `starts`.
fn plan_controller(
    lambda1: f64,
    s1: f64,
    st: &Opti2Settings,
    starts: Vec<(usize, f64)>,
) -> DualPmpSegments {
    let pmp = crate::case2::DualPmp {
        costates: crate::hamiltonian::Costates {
            lambda1,
            lambda2: starts.first().map_or(0.0, |s| s.1),
            lambda_d: st.lambda_d,
        },
        s: (s1, 0.0),
        grid: st.grid,
    };
    DualPmpSegments::new(pmp, starts)
}

struct Segments<'a> {
    net: crate::case2::dual::Dual<'a>,
    st: &'a Opti2Settings,
    s1: f64,
    lambda1: f64,
    /// Each piece's price in the previous s1 trial.
    hint: &'a Prices,
    passes: std::cell::Cell<usize>,
}

impl Segments<'_> {
    fn controller(&self, starts: Vec<(usize, f64)>) -> DualPmpSegments {
        plan_controller(self.lambda1, self.s1, self.st, starts)
    }

    fn trial(
        &self,
        plan: Vec<(usize, f64)>,
        range: std::ops::Range<usize>,
        start: State,
    ) -> Result<Trial> {
        self.passes.set(self.passes.get() + 1);
        let mut c = self.controller(plan);
        match crate::case2::simulate::simulate_dual_range(self.net, &mut c, range, start, false) {
            Ok(r) => Ok(Trial::Ran(r.end)),
            Err(crate::Error::NoAdmissibleControl { time_s, .. }) => {
                let k = self
                    .net
                    .drive
                    .steps
                    .iter()
                    .position(|s| s.time_s >= time_s - 1e-9)
                    .unwrap_or(0);
                Ok(Trial::Dry(k))
            }
            Err(e) => Err(e),
        }
    }

    /// The end state of `plan` over `range`, reusing `known` when the search already ran it.
    fn end_of(
        &self,
        known: Option<State>,
        plan: &[(usize, f64)],
        range: std::ops::Range<usize>,
        start: State,
    ) -> Result<Option<State>> {
        if known.is_some() {
            return Ok(known);
        }
        Ok(match self.trial(plan.to_vec(), range, start)? {
            Trial::Ran(end) => Some(end),
            Trial::Dry(_) => None,
        })
    }

    /// The voltage U_c must have at step `k` for the eSC burst there, with the battery near
    /// SOC `soc`: the step's floor (the hard minimum or the battery's highest voltage plus
    /// the margin, [`crate::case2::DualNet::u_c_floor`]) plus what the DC/DC cannot supply
    /// during the step, plus 20 mV (the SOC, hence the floor, moves a little by then).
    fn need(&self, k: usize, soc: f64) -> f64 {
        let p = self.net.point(k, soc, self.net.supercap.voltage_max_v);
        let s = p.view.step;
        let floor = p.u_c_floor;
        let sc = self.net.supercap;
        // The supercapacitor's share of the burst with the DC/DC at its limit, drawn near
        // the floor (a power load draws most there).
        let r = sc.resistance_ohm + 0.5 * s.dt_s / sc.capacitance_f;
        let i_sc = crate::battery::source_current(
            floor,
            r,
            s.i_esc - self.net.dcdc.current_max_a,
            s.p_esc_w,
        )
        .unwrap_or(f64::INFINITY);
        floor + i_sc.max(0.0) * s.dt_s / sc.capacitance_f + 0.02
    }

    /// A plan over the whole cycle using known split steps (from a nearby s1): each piece
    /// is solved on its own (and split further if it must be); `None` if a piece runs dry.
    fn solve_with(&self, splits: &[usize], soc0: f64, u_c0: f64) -> Result<Option<Plan>> {
        let n = self.net.len();
        let mut bounds: Vec<usize> = splits.iter().copied().filter(|&k| k > 0 && k < n).collect();
        bounds.push(n);
        let (mut a, mut state) = (0usize, State::at(soc0, u_c0));
        let (mut starts, mut u_c, mut slopes) = (Vec::new(), Vec::new(), Vec::new());
        let mut all_ok = true;
        for &b in &bounds {
            let target = if b == n {
                u_c0
            } else {
                self.need(b, state.soc)
            };
            let piece = self.solve(a, b, state, target, 0)?;
            match self.end_of(piece.end, &piece.starts, a..b, state)? {
                Some(e) => state = e,
                None => return Ok(None),
            }
            starts.extend(piece.starts);
            u_c.extend(piece.u_c);
            slopes.extend(piece.slopes);
            all_ok &= piece.converged;
            a = b;
        }
        Ok(Some(Plan {
            starts,
            u_c,
            slopes,
            converged: all_ok,
            end: Some(state),
        }))
    }

    /// The previous trial's price and slope for the piece starting at `a`.
    fn hinted(&self, a: usize) -> Option<(f64, f64)> {
        self.hint.iter().find(|h| h.0 == a).map(|h| (h.1, h.2))
    }

    /// λ2 plan over `a..b` from `start` reaching `target` at `b`.
    fn solve(&self, a: usize, b: usize, start: State, target: f64, depth: usize) -> Result<Plan> {
        self.solve_from(a, b, start, target, depth, None)
    }

    /// [`Self::solve`], aimed (when aiming) at the price `from` where the previous trial
    /// has none for this piece.
    fn solve_from(
        &self,
        a: usize,
        b: usize,
        start: State,
        target: f64,
        depth: usize,
        from: Option<f64>,
    ) -> Result<Plan> {
        let (soc, u_a) = (start.soc, start.u_c);
        let c_sc = self.net.supercap.capacitance_f;
        let lam = |s2: f64| -s2 * u_a * c_sc;
        let dry = self.net.supercap.hard_min_v - target - 1.0;
        let fallback = |s2: f64| Plan {
            starts: vec![(a, lam(s2))],
            u_c: vec![u_a],
            slopes: vec![f64::NAN],
            converged: false,
            end: None,
        };
        let from = from.filter(|_| self.st.aim).map(|s2| (s2, f64::NAN));
        let hinted = self.hinted(a).or(from);
        // The slope of the last two residuals of trials that ran (the previous s1 trial's
        // until there are two; one across a dry run is a jump's, not a slope).
        let slope = std::cell::Cell::new(hinted.map_or(f64::NAN, |h| h.1));
        let last = std::cell::Cell::new(None::<(f64, f64)>);
        let residual = |s2: f64| {
            let t = self.trial(vec![(a, lam(s2))], a..b, start)?;
            let r = match t {
                Trial::Ran(end) => end.u_c - target,
                Trial::Dry(k) => dry - 1e-9 * (b - k) as f64,
            };
            let ran = matches!(t, Trial::Ran(..)).then_some((s2, r));
            if let (Some((x0, r0)), Some(_)) = (last.replace(ran), ran) {
                slope.set((r - r0) / (s2 - x0));
            }
            Ok((r, t))
        };
        // A jump located to 1e-4 (relative) is enough to find where the supercapacitor runs dry.
        let searched = match hinted {
            Some((s2, sl)) if self.st.aim => {
                let aim = Aim {
                    x0: s2,
                    slope: sl,
                    max_step: WARM_HALF_WIDTH,
                };
                shoot_aimed(&self.st.supercap, aim, 0.5, 1e-4, residual)
            }
            Some((s2, _)) => {
                let mut st = self.st.supercap;
                st.initial_bracket = [s2 - WARM_HALF_WIDTH, s2 + WARM_HALF_WIDTH];
                shoot_safeguarded(&st, 0.5, 1e-4, residual)
            }
            None => shoot_safeguarded(&self.st.supercap, 0.5, 1e-4, residual),
        };
        let sh = match searched {
            Ok(sh) => sh,
            // No bracket or no convergence on this piece: keep the last price, not converged.
            Err(crate::Error::Shooting(_)) => {
                return Ok(fallback(self.st.supercap.initial_bracket[1]))
            }
            Err(e) => return Err(e),
        };
        let (below, above) = match sh.outcome {
            Outcome::Converged(s) => {
                let end = match s.payload {
                    Trial::Ran(end) => Some(end),
                    Trial::Dry(_) => None,
                };
                return Ok(Plan {
                    starts: vec![(a, lam(s.x))],
                    u_c: vec![u_a],
                    slopes: vec![slope.get()],
                    converged: true,
                    end,
                });
            }
            Outcome::Jump { below, above } => (below, above),
        };
        // The residual jumps: below, the supercapacitor runs dry at step k; above, it
        // survives and overshoots. The hard limit binds at k: split there.
        let k = match below.payload {
            Trial::Dry(k) if depth < MAX_SPLITS && k > a && k < b => k,
            _ => return Ok(fallback(above.x)),
        };
        // The first piece's price lies close to the jump's: there the supercapacitor just
        // lasts until k.
        let first = self.solve_from(a, k, start, self.need(k, soc), depth + 1, Some(below.x))?;
        let Some(at_k) = self.end_of(first.end, &first.starts, a..k, start)? else {
            return Ok(fallback(above.x));
        };
        let second = self.solve(k, b, at_k, target, depth + 1)?;
        Ok(Plan {
            starts: [first.starts, second.starts].concat(),
            u_c: [first.u_c, second.u_c].concat(),
            slopes: [first.slopes, second.slopes].concat(),
            converged: first.converged
                && second.converged
                && matches!(above.payload, Trial::Ran(..)),
            end: second.end,
        })
    }
}

/// Solves OPTI2: shooting on s1 (ΔSOC = 0) around a λ2 plan for each trial s1. The plan
/// shoots λ2(0) so that ΔU_c = 0; where ΔU_c(λ2(0)) jumps because the supercapacitor would
/// run dry at some step k (a state constraint binding), the cycle is split at k, with
/// U_c(k) just above what the eSC burst there needs, and each piece gets its own λ2 — the
/// co-state jump PMP prescribes where a state constraint becomes active.
pub fn solve_opti2(
    net: crate::case2::dual::Dual,
    soc0: f64,
    u_c0: f64,
    st: &Opti2Settings,
) -> Result<Opti2> {
    solve_opti2_with(net, soc0, u_c0, st, &crate::progress::Silent)
}

/// [`solve_opti2`], telling `progress` of every trial s1 (each a full λ2 plan).
pub fn solve_opti2_with(
    net: crate::case2::dual::Dual,
    soc0: f64,
    u_c0: f64,
    st: &Opti2Settings,
    progress: &dyn crate::progress::Progress,
) -> Result<Opti2> {
    let u_oc = net.battery.at(soc0).u_oc;
    let passes = std::cell::Cell::new(0usize);
    let guess = (st.s1_warm_half_width > 0.0)
        .then(|| case1_guess(net, soc0, st))
        .flatten();
    progress.start("OPTI2 shooting (s1 trials)", 0);
    // The aimed searches take another path to the root than the bracketed ones, through
    // other λ2 plans: where one of those cannot be driven (the supercapacitor runs dry) or a
    // search finds no root, the other search runs instead, from the start (the bracketed
    // after the aimed, the aimed after the bracketed); if both fail, the bracketed search's
    // error (the default method's) is the one reported.
    let outer = match search_s1(net, soc0, u_c0, st, guess, &passes, progress) {
        Err(e @ (crate::Error::NoAdmissibleControl { .. } | crate::Error::Shooting(_))) => {
            let other = Opti2Settings {
                aim: !st.aim,
                ..*st
            };
            match search_s1(net, soc0, u_c0, &other, guess, &passes, progress) {
                Err(_) if !st.aim => Err(e),
                second => second,
            }
        }
        other => other,
    };
    progress.finish();
    let outer = outer?;
    let (shot, conv) = match outer.outcome {
        Outcome::Converged(s) => (s, true),
        Outcome::Jump { below, above } => {
            if below.residual.abs() <= above.residual.abs() {
                (below, false)
            } else {
                (above, false)
            }
        }
    };
    let plan = shot.payload;
    let lambda1 = lambda_from_s(shot.x, u_oc, net.battery.capacity_as);
    let mut c = plan_controller(lambda1, shot.x, st, plan.clone());
    let run = crate::case2::simulate::simulate_dual(net, &mut c, soc0, u_c0, true)?;
    passes.set(passes.get() + 1);
    debug_assert_eq!(run.delta_soc().to_bits(), shot.residual.to_bits());
    // Converged means what the user asked for: both end states within their tolerances.
    let converged = (conv || run.delta_soc().abs() <= st.battery.tolerance)
        && run.delta_soc().abs() <= st.battery.tolerance
        && run.delta_u_c().abs() <= st.supercap.tolerance;
    let lambda2_0 = plan.first().map_or(0.0, |p| p.1);
    let s2_end = run
        .history
        .as_ref()
        .and_then(|h| h.last())
        .and_then(|r| r.decision.lambda2)
        .map_or(f64::NAN, |l2| {
            -l2 / (net.supercap.capacitance_f * run.u_c_end)
        });
    Ok(Opti2 {
        s2_end,
        lambda1,
        lambda2_0,
        s: (shot.x, -lambda2_0 / (u_c0 * net.supercap.capacitance_f)),
        iterations: passes.get(),
        converged,
        run,
        segments: plan.iter().map(|p| p.0).collect(),
    })
}

/// OPTI2's shooting on s1 from `guess` (case study 1's s1, else the settings' bracket),
/// each trial a λ2 plan (the payload); `passes` counts the passes over parts of the cycle.
fn search_s1(
    net: crate::case2::dual::Dual,
    soc0: f64,
    u_c0: f64,
    st: &Opti2Settings,
    guess: Option<f64>,
    passes: &std::cell::Cell<usize>,
    progress: &dyn crate::progress::Progress,
) -> Result<crate::shooting::Shooting<Vec<(usize, f64)>>> {
    let u_oc = net.battery.at(soc0).u_oc;
    let n = net.len();
    let c_sc = net.supercap.capacitance_f;
    // The split steps and their prices barely move with s1: each trial starts from the
    // previous one's plan, as `(first step, s2 there)`.
    // Aimed, each piece's price moves with s1 as it moved between the last two trials
    // (a piece's s2 follows s1 closely: about 0.7 per unit on the default scenario).
    let hint: std::cell::RefCell<Prices> = std::cell::RefCell::new(Vec::new());
    let last_two: std::cell::RefCell<[Option<(f64, Prices)>; 2]> =
        std::cell::RefCell::new([None, None]);
    let trial = |s1: f64| {
        let known = match &*last_two.borrow() {
            [Some((s1a, a)), Some((s1b, b))] if st.aim && s1a != s1b => a
                .iter()
                .map(|&(k, s2, slope)| {
                    let moved = b
                        .iter()
                        .find(|h| h.0 == k)
                        .map(|h| (s2 - h.1) / (s1a - s1b));
                    match moved {
                        Some(d) if (s2 + d * (s1 - s1a)).is_finite() => {
                            (k, s2 + d * (s1 - s1a), slope)
                        }
                        _ => (k, s2, slope),
                    }
                })
                .collect(),
            _ => hint.borrow().clone(),
        };
        let seg = Segments {
            net,
            st,
            s1,
            lambda1: lambda_from_s(s1, u_oc, net.battery.capacity_as),
            hint: &known,
            passes: std::cell::Cell::new(0),
        };
        let splits: Vec<usize> = known.iter().map(|h| h.0).collect();
        let warm = if splits.is_empty() {
            None
        } else {
            seg.solve_with(&splits, soc0, u_c0)?
        };
        let plan = match warm {
            Some(p) => p,
            None => seg.solve(0, n, State::at(soc0, u_c0), u_c0, 0)?,
        };
        // The plan's end state is its pieces' (the same steps from the same states, bit for
        // bit, as one pass of the whole plan); only a plan whose end is not known is run.
        let soc_end = match plan.end {
            Some(end) => end.soc,
            None => {
                let mut c = seg.controller(plan.starts.clone());
                let run = crate::case2::simulate::simulate_dual(net, &mut c, soc0, u_c0, false)?;
                passes.set(passes.get() + 1);
                run.soc_end
            }
        };
        *hint.borrow_mut() = plan
            .starts
            .iter()
            .zip(&plan.u_c)
            .zip(&plan.slopes)
            .map(|((&(k, lam2), &u_k), &slope)| (k, -lam2 / (u_k * c_sc), slope))
            .collect();
        {
            let mut two = last_two.borrow_mut();
            two[1] = two[0].take();
            two[0] = Some((s1, hint.borrow().clone()));
        }
        passes.set(passes.get() + seg.passes.get());
        progress.advance(1);
        crate::progress::check(progress)?;
        Ok((soc_end - soc0, plan.starts))
    };
    match guess {
        Some(g) if st.aim => {
            let aim = Aim {
                x0: g,
                slope: f64::NAN,
                max_step: st.s1_warm_half_width,
            };
            shoot_aimed(&st.battery, aim, 0.5, 1e-12, trial)
        }
        Some(g) => {
            let mut outer_settings = st.battery;
            outer_settings.initial_bracket = [g - st.s1_warm_half_width, g + st.s1_warm_half_width];
            shoot_safeguarded(&outer_settings, 0.5, 1e-12, trial)
        }
        None => shoot_safeguarded(&st.battery, 0.5, 1e-12, trial),
    }
}
