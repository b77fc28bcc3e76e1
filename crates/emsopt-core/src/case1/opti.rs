//! OPTI1: the offline PMP optimum of case study 1. The constant co-state λ1 is found on the
//! equivalence factor `s1 = −λ1/(U_oc(SOC0)·Q_bat)` so that ΔSOC = 0: by passes aimed at
//! the root of the previous pass's [`Envelope`], then, if need be, by shooting.

use crate::case1::simulate::{simulate_single, SingleRun};
use crate::case1::single::Single;
use crate::case1::{
    minimise_single_recording, SingleController, SingleDecision, SingleNet, SinglePmp,
};
use crate::envelope::Envelope;
use crate::error::Result;
use crate::flows::Infeasible;
use crate::hamiltonian::lambda_from_s;
use crate::kernel::TorqueFactorCache;
use crate::minimiser::SearchGrid;
use crate::shooting::{shoot, Outcome, ShootingSettings};
use serde::{Deserialize, Serialize};

/// Settings of OPTI1.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Opti1Settings {
    /// Step-wise search grid.
    pub grid: SearchGrid,
    /// Shooting on s1; `tolerance` is on ΔSOC as a fraction (1e-4 = 0.01 % SOC).
    pub shooting: ShootingSettings,
    /// Passes that read s1 off the [`Envelope`] of the pass before (the first at the middle
    /// of `shooting.initial_bracket`, the first two or more on a coarse grid) before the
    /// shooting takes over; 0: shooting only. Without refinement only (the envelope is the
    /// grid's).
    #[serde(default = "default_envelope_passes")]
    pub envelope_passes: usize,
}

/// None: on the polarising battery of the regulated net the charge a step takes depends on
/// the polarisation the earlier steps left, which the envelope's frozen model of ΔSOC(c)
/// does not see, and over the bundled cycles the envelope passes take 99 passes where the
/// shooting alone takes 83 (`cargo test --release -p emsopt-io --test case1
/// opti1_by_envelope -- --nocapture`). On the unpolarised battery they found s1 in 4 or 5
/// where the shooting took 6 to 12; `envelope_passes = 8` turns them on.
fn default_envelope_passes() -> usize {
    0
}

impl Default for Opti1Settings {
    fn default() -> Self {
        Opti1Settings {
            grid: SearchGrid::default(),
            shooting: ShootingSettings {
                initial_bracket: [2.0, 4.0],
                tolerance: 1e-4,
                max_evaluations: 100,
            },
            envelope_passes: default_envelope_passes(),
        }
    }
}

/// The solution.
#[derive(Clone, Debug, PartialEq)]
pub struct Opti1 {
    /// The chosen run, with history.
    pub run: SingleRun,
    /// λ1, J.
    pub lambda1: f64,
    /// s1, –.
    pub s1: f64,
    /// Full passes of the cycle used (aimed, coarse ones included, and shot).
    pub iterations: usize,
    /// When ΔSOC(s1) jumped over zero: the other side's (s1, ΔSOC, corrected fuel kg).
    pub other_side: Option<(f64, f64, f64)>,
}

/// What OPTI1 reports beyond its run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Opti1Detail {
    /// λ1, J.
    pub lambda1_j: f64,
    /// s1, –.
    pub s1: f64,
    /// Full passes of the cycle used.
    pub iterations: usize,
    /// When ΔSOC(s1) jumped over zero: the other side's (s1, ΔSOC, corrected fuel kg).
    pub other_side: Option<(f64, f64, f64)>,
}

/// OPTI1 as a strategy of a study, with its settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Opti1Strategy(pub Opti1Settings);

impl crate::study::Solve for Opti1Strategy {
    fn strategy(&self) -> crate::strategy::Strategy {
        crate::strategy::Strategy::OPTI1
    }

    fn run(&self, ctx: &crate::study::Context<'_>) -> Result<crate::study::Outcome> {
        let o = solve_opti1_with(
            ctx.single(),
            ctx.model.start.soc_case1,
            &self.0,
            ctx.progress,
        )?;
        Ok(crate::study::Outcome {
            run: crate::study::Run::Single(o.run),
            detail: crate::study::Detail::Opti1(Opti1Detail {
                lambda1_j: o.lambda1,
                s1: o.s1,
                iterations: o.iterations,
                other_side: o.other_side,
            }),
        })
    }
}

/// The PMP controller for a given `s1`.
pub fn single_pmp_for(net: &Single, soc0: f64, s1: f64, grid: SearchGrid) -> SinglePmp {
    let u_oc = net.battery.at(soc0).u_oc;
    SinglePmp {
        lambda1: lambda_from_s(s1, u_oc, net.battery.capacity_as),
        s1,
        grid,
    }
}

/// Solves OPTI1 from `soc0`. Builds a [`TorqueFactorCache`] for its passes unless `net` has one.
pub fn solve_opti1(net: Single, soc0: f64, settings: &Opti1Settings) -> Result<Opti1> {
    solve_opti1_with(net, soc0, settings, &crate::progress::Silent)
}

/// [`solve_opti1`], telling `progress` of every pass.
///
/// First up to `settings.envelope_passes` passes, each at the root of the [`Envelope`] of
/// the pass before: a pass on the scenario's grid that ends within the tolerance is the
/// solution, as it is for the shooting (every pass is exact; the envelope only chooses
/// where to look). When none does, the shooting of [`Opti1Settings::shooting`] (its
/// `max_evaluations` its own) finds s1 from the bracket those passes narrowed.
pub fn solve_opti1_with(
    net: Single,
    soc0: f64,
    settings: &Opti1Settings,
    progress: &dyn crate::progress::Progress,
) -> Result<Opti1> {
    let own;
    let net = if net.has_factors(settings.grid.points) {
        net
    } else {
        own = TorqueFactorCache::new(net.drive, settings.grid.points);
        net.with_cache(&own)
    };
    progress.start("OPTI1 passes", 0);
    let by_envelope = by_envelope(net, soc0, settings, progress);
    let r = match by_envelope {
        Ok(Ahead::Solved(o)) => Ok(*o),
        Ok(Ahead::Bracket(b, used)) => {
            by_shooting(net, soc0, settings, b, progress).map(|mut o| {
                o.iterations += used;
                o
            })
        }
        Err(e) => Err(e),
    };
    progress.finish();
    r
}

/// Candidates of the envelope passes' coarse grid (see [`by_envelope`]).
const COARSE_POINTS: usize = 11;

/// What the envelope passes found.
enum Ahead {
    Solved(Box<Opti1>),
    /// No pass within the tolerance: the shooting's first bracket and the passes used.
    Bracket([f64; 2], usize),
}

/// The PMP controller that also records each step's [`Envelope`].
struct EnvelopePmp<'e> {
    pmp: SinglePmp,
    envelope: &'e mut Envelope,
    candidates: Vec<(f64, f64)>,
}

impl SingleController for EnvelopePmp<'_> {
    #[inline(always)]
    fn decide(&mut self, p: &SingleNet) -> std::result::Result<SingleDecision, Infeasible> {
        let lhv = p.view.lhv;
        let cands = &mut self.candidates;
        let mut n = 0;
        let b = minimise_single_recording(
            p,
            self.pmp.lambda1,
            &self.pmp.grid,
            #[inline(always)]
            |start, m, x| {
                if let Some(slots) = cands.get_mut(start..start + m.len()) {
                    for ((slot, &m), &x) in slots.iter_mut().zip(m).zip(x) {
                        *slot = (x, lhv * m);
                    }
                    n = start + m.len();
                }
            },
        )?;
        self.envelope
            .add_step(&cands[..n], p.view.step.dt_s / p.capacity_as());
        Ok(SingleDecision {
            i_alt: b.control,
            lambda1: Some(self.pmp.lambda1),
            s1: Some(self.pmp.s1),
            hamiltonian: Some(b.value),
        })
    }

    /// The stops as the shooting's passes decide them.
    fn engine_mode(
        &mut self,
        p: &SingleNet,
        c: &crate::start_stop::StopChoice<crate::case1::SingleFlows>,
    ) -> std::result::Result<crate::start_stop::EngineMode, Infeasible> {
        self.pmp.engine_mode(p, c)
    }
}

/// One PMP pass at `s1` from `soc0`, with history, that also records its steps into
/// `envelope` (over the window it was started with, [`Envelope::start`]): the run is
/// [`simulate_single`]'s with [`single_pmp_for`], bit for bit.
pub fn envelope_pass(
    net: Single,
    soc0: f64,
    s1: f64,
    grid: SearchGrid,
    envelope: &mut Envelope,
) -> Result<SingleRun> {
    let mut c = EnvelopePmp {
        pmp: single_pmp_for(&net, soc0, s1, grid),
        envelope,
        candidates: vec![(0.0, 0.0); grid.points.max(2)],
    };
    simulate_single(net, &mut c, soc0, true)
}

/// Up to `settings.envelope_passes` exact passes, each at the envelope root of the one
/// before.
fn by_envelope(
    net: Single,
    soc0: f64,
    settings: &Opti1Settings,
    progress: &dyn crate::progress::Progress,
) -> Result<Ahead> {
    let [lo, hi] = settings.shooting.initial_bracket;
    let tol = settings.shooting.tolerance;
    let valid = lo.is_finite() && hi.is_finite() && lo < hi;
    if settings.envelope_passes == 0 || settings.grid.refine_iterations > 0 || !valid {
        return Ok(Ahead::Bracket([lo, hi], 0));
    }
    let u0 = net.battery.at(soc0).u_oc;
    let mut envelope = Envelope::with_capacity(8 * net.len());
    // The closest trial of each sign: (s1, ΔSOC).
    let (mut below, mut above) = (None::<(f64, f64)>, None::<(f64, f64)>);
    let mut s1 = 0.5 * (lo + hi);
    // The last pass's ΔSOC, what its envelope predicted for this pass, and its grid.
    let mut last: Option<(f64, f64, bool)> = None;
    let mut gain = 1.0;
    let mut used = 0;
    // The first passes, far from the root, only guide: on a coarse grid, a few times
    // cheaper, whose root lies close to the fine one's (on the bundled cycles within
    // 0.01 in s1). At least two, the second measuring the gain below, unless the first
    // lands within 100 tolerances; more while they end over 300 tolerances off, up to four.
    let mut coarse_left = if settings.grid.points > 2 * COARSE_POINTS {
        4
    } else {
        0
    };
    let mut coarse_done = 0;
    // The window of c = s1·U_oc(SOC0) whose jumps each pass keeps: all of them for the
    // first, then a fraction of the move expected.
    let mut window = [f64::NEG_INFINITY, f64::INFINITY];
    while used < settings.envelope_passes {
        let coarse = coarse_left > 0;
        let grid = if coarse {
            SearchGrid {
                points: COARSE_POINTS,
                ..settings.grid
            }
        } else {
            settings.grid
        };
        envelope.start(window);
        let r = envelope_pass(net, soc0, s1, grid, &mut envelope);
        used += 1;
        progress.advance(1);
        crate::progress::check(progress)?;
        let run = match r {
            Ok(run) => run,
            // Drained or filled before the end (a long trip from a far-off s1): the SOC
            // reached bounds the root as in the shooting, and the part driven, aimed at
            // sustaining its charge, guides the next pass.
            Err(crate::Error::NoAdmissibleControl { soc, time_s, .. })
                if !envelope.is_empty() && failed_on_its_state(&net, soc0, time_s) =>
            {
                let r = soc - soc0;
                if coarse {
                    coarse_left -= 1;
                    coarse_done += 1;
                }
                keep_closest(&mut below, &mut above, s1, r);
                let c0 = s1 * u0;
                let Some((c, _)) = envelope.root_near(c0, 0.0, 0.5 * tol) else {
                    break;
                };
                last = None;
                window = [f64::NEG_INFINITY, f64::INFINITY];
                let next = c / u0;
                if !next.is_finite() || next == s1 {
                    break;
                }
                s1 = next;
                continue;
            }
            Err(crate::Error::NoAdmissibleControl { .. }) => break,
            Err(e) => return Err(e),
        };
        let r = run.delta_soc();
        if coarse {
            coarse_left -= 1;
            coarse_done += 1;
            if r.abs() <= 100.0 * tol || (coarse_done >= 2 && r.abs() <= 300.0 * tol) {
                coarse_left = 0;
            }
        } else {
            if r.abs() <= tol {
                let c = single_pmp_for(&net, soc0, s1, settings.grid);
                return Ok(Ahead::Solved(Box::new(Opti1 {
                    run,
                    lambda1: c.lambda1,
                    s1,
                    iterations: used,
                    other_side: None,
                })));
            }
        }
        keep_closest(&mut below, &mut above, s1, r);
        // Aiming has stopped paying (a residual that jumps, or a long trip whose SOC answers
        // far from the frozen model): the shooting goes on.
        if matches!(last, Some((r0, _, was_coarse)) if was_coarse == coarse && r.abs() > 0.5 * r0.abs())
        {
            break;
        }
        // The trajectory answers a change of s1 by a share `gain` of what the frozen
        // envelope predicts (the SOC it moves shifts U_oc, R and the charge acceptance):
        // measured between the last two passes on the same grid, it sets the envelope's
        // target so that the next pass lands on ΔSOC = 0, not the frozen model.
        if let Some((r0, predicted, was_coarse)) = last {
            let g = (r - r0) / (predicted - r0);
            if was_coarse == coarse && g.is_finite() && (0.05..=5.0).contains(&g) {
                gain = g;
            }
        }
        let target = r - r / gain;
        let c0 = s1 * u0;
        let Some((c, predicted)) = envelope.root_near(c0, target, 0.5 * tol) else {
            break;
        };
        last = Some((r, predicted, coarse));
        let next = c / u0;
        // The next root lies within a fraction of this move (a tenth, as a rule): half of it
        // is kept, and a pass whose root lies beyond its window goes to the window's end.
        // A coarse pass's root is the coarse grid's, off the fine one's by up to 0.01 in s1
        // on the bundled cycles: the first fine pass keeps 2 % of c around it.
        // A root at the window's end may lie beyond it: the next pass keeps every c.
        let mut reach = 0.5 * (c - c0).abs().max(1e-9 * c.abs());
        if coarse {
            reach = reach.max(0.02 * c.abs());
        }
        window = if c == window[0] || c == window[1] {
            [f64::NEG_INFINITY, f64::INFINITY]
        } else {
            [c - reach, c + reach]
        };
        if !next.is_finite() || next == s1 {
            break;
        }
        s1 = next;
    }
    // The first bracket: the closest passes of each sign (a coarse pass's sign, far from
    // the root, is the fine grid's; the shooting evaluates both ends again), else the
    // settings' bracket narrowed by the side known, else from that side as wide as the
    // last move.
    let width = |x: f64| (s1 - x).abs().max(1e-3 * x.abs()).max(1e-6);
    let bracket = match (below, above) {
        (Some(b), Some(a)) if b.0 < a.0 => [b.0, a.0],
        (Some(b), None) if b.0 < hi => [b.0, hi],
        (Some(b), None) => [b.0, b.0 + width(b.0)],
        (None, Some(a)) if lo < a.0 => [lo, a.0],
        (None, Some(a)) => [a.0 - width(a.0), a.0],
        _ => [lo, hi],
    };
    Ok(Ahead::Bracket(bracket, used))
}

/// Keeps the trial `(s1, ΔSOC)` if it is the closest yet to the root on its side: the
/// largest s1 below zero, the smallest above.
fn keep_closest(below: &mut Option<(f64, f64)>, above: &mut Option<(f64, f64)>, s1: f64, r: f64) {
    if r < 0.0 {
        if below.is_none_or(|b| s1 > b.0) {
            *below = Some((s1, r));
        }
    } else if above.is_none_or(|a| s1 < a.0) {
        *above = Some((s1, r));
    }
}

/// Whether a pass that found no admissible control at `time_s` failed on the state it had
/// reached: the same step has admissible controls from the start's SOC `soc0`, so it was
/// the SOC the pass drove to (drained or filled) that left none, and that SOC bounds the
/// root. A step with no admissible control from `soc0` either is the plant's (a torque the
/// engine cannot give, a load the storage cannot carry), whatever s1.
fn failed_on_its_state(net: &Single, soc0: f64, time_s: f64) -> bool {
    let k = net
        .drive
        .steps
        .iter()
        .position(|s| s.time_s >= time_s - 1e-9);
    k.is_some_and(|k| net.point(k, soc0).admissible().is_ok())
}

/// The shooting on s1 from the first bracket `bracket`.
fn by_shooting(
    net: Single,
    soc0: f64,
    settings: &Opti1Settings,
    bracket: [f64; 2],
    progress: &dyn crate::progress::Progress,
) -> Result<Opti1> {
    // Every pass keeps its history, so the chosen one needs no extra pass.
    let tol = settings.shooting.tolerance;
    let shooting = ShootingSettings {
        initial_bracket: bracket,
        ..settings.shooting
    };
    let sh = shoot(&shooting, |s1| {
        let mut c = single_pmp_for(&net, soc0, s1, settings.grid);
        let r = simulate_single(net, &mut c, soc0, true);
        progress.advance(1);
        crate::progress::check(progress)?;
        match r {
            Ok(r) => Ok((r.delta_soc(), Ok(r))),
            // A trial that drains the battery to its floor (or fills it) ends where no control
            // is left: the SOC it reached says on which side of the root `s1` lies (long
            // trips meet this with a first bracket far from the optimum), so the search goes
            // on with it as a bound.
            Err(e @ crate::Error::NoAdmissibleControl { soc, time_s, .. })
                if (soc - soc0).abs() > tol && failed_on_its_state(&net, soc0, time_s) =>
            {
                Ok((soc - soc0, Err(e)))
            }
            // Any other step without an admissible control (a torque the engine cannot give,
            // a load the storage cannot carry) is the plant's, whatever s1: its error, not a
            // residual, so that the search reports it instead of widening its bracket.
            Err(e) => Err(e),
        }
    })?;
    let lhv = net.drive.lhv_j_per_kg;
    let (chosen, other) = match sh.outcome {
        Outcome::Converged(s) => (s, None),
        Outcome::Jump { below, above } => match (&below.payload, &above.payload) {
            (Ok(b), Ok(a)) => {
                // Both sides priced at the same equivalence factor, the jump's own: the
                // comparison PMP itself makes, J + s·ΔE.
                let s = 0.5 * (below.x + above.x);
                let fb = b.totals.corrected_fuel_kg(s, lhv);
                let fa = a.totals.corrected_fuel_kg(s, lhv);
                if fb <= fa {
                    (below, Some((above.x, above.residual, fa)))
                } else {
                    (above, Some((below.x, below.residual, fb)))
                }
            }
            // One side ran into a state limit: the other is the closest feasible run.
            (Ok(_), Err(_)) => (below, None),
            (Err(_), _) => (above, None),
        },
    };
    let c = single_pmp_for(&net, soc0, chosen.x, settings.grid);
    Ok(Opti1 {
        run: chosen.payload?,
        lambda1: c.lambda1,
        s1: chosen.x,
        iterations: sh.evaluations,
        other_side: other,
    })
}
