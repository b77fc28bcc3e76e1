//! Case 1's step-wise search (spec (23)): the alternator current that minimises the step's
//! Hamiltonian over a grid of candidates, on [`super::plant`]'s lean form.

use super::plant::{SingleNet, SingleSearchNet, Source, TorqueFactors};
use crate::flows::Infeasible;
use crate::hamiltonian::h_single;
use crate::minimiser::{first_min, refine_1d, Best, Linspace, SearchGrid};
use crate::table::Curve;

/// Candidates evaluated per pass of [`scan`] (its scratch lives on the stack): at most
/// this many reach each call of its `visit`: the one lane width.
pub use crate::minimiser::CHUNK;

#[doc(hidden)]
/// Every candidate of `set` through the step, in index order and in chunks:
/// `visit(start, t_ice, i_bat)` with the engine torques (N·m, for
/// [`SingleSearchNet::fuel`]) and battery currents (A) of candidates `start..start + n`.
/// The one kernel of the step-wise search and of DP1's stage cost. In short passes over
/// chunks of 32 candidates, so that the processor overlaps many candidates' long
/// chains of dependent operations (two table look-ups and a division each); `factors`
/// other than none give the candidates' engine torques by their torque factors. The same
/// values as [`SingleSearchNet::fuel_and_charge`] candidate by candidate.
#[inline(always)]
pub fn scan<C: Curve>(
    lean: &SingleSearchNet<C>,
    set: &Linspace,
    factors: TorqueFactors,
    mut visit: impl FnMut(usize, &[f64], &[f64]),
) {
    let mut cur = [0.0; CHUNK];
    let mut t = [0.0; CHUNK];
    let mut i_bat = [0.0; CHUNK];
    let mut a = [0.0; CHUNK];
    let mut start = 0;
    while start < set.n {
        let m = (set.n - start).min(CHUNK);
        set.fill(start, &mut cur[..m]);
        match factors.0 {
            Source::Cached(cached) => {
                let cached = &cached[start..start + m];
                for k in 0..m {
                    (t[k], i_bat[k]) = lean.torque_cached(cur[k], cached[k]);
                }
            }
            Source::Computed(_) => {
                lean.factors(&cur[..m], &mut a[..m]);
                for k in 0..m {
                    (t[k], i_bat[k]) = lean.torque_cached(cur[k], a[k]);
                }
            }
            Source::Map => {
                // `a` holds the efficiencies here.
                lean.efficiencies(&cur[..m], &mut a[..m]);
                for k in 0..m {
                    (t[k], i_bat[k]) = lean.torque(cur[k], a[k]);
                }
            }
        }
        visit(start, &t[..m], &i_bat[..m]);
        start += m;
    }
}

#[doc(hidden)]
/// The candidate of `set` with the lowest value and that value, ties keeping the lowest
/// index (so the result does not depend on floating-point noise in the order of
/// evaluation); `usize::MAX` and +∞ when every value is +∞ or NaN. [`scan`]'s chunks with
/// their cost rates (kg/s, +∞ above full load, [`SingleSearchNet::fuels`]):
/// `value(start, cost, i_bat, out)` writes the values of candidates `start..` into `out`.
/// The one minimisation of the step-wise search (H) and of DP1 (stage cost plus
/// cost-to-go).
#[inline(always)]
pub fn scan_first_min<C: Curve>(
    lean: &SingleSearchNet<C>,
    set: &Linspace,
    factors: TorqueFactors,
    mut value: impl FnMut(usize, &[f64], &[f64], &mut [f64]),
) -> (usize, f64) {
    // A chunk's best replaces the best so far only when lower, so ties keep the lowest index.
    let (mut best_v, mut best_j) = (f64::INFINITY, usize::MAX);
    scan(
        lean,
        set,
        factors,
        #[inline(always)]
        |start, t, i_bat| {
            let m = t.len();
            let (mut cost, mut v) = ([0.0; CHUNK], [0.0; CHUNK]);
            lean.fuels(t, &mut cost[..m]);
            value(start, &cost[..m], i_bat, &mut v[..m]);
            let (k, x) = first_min(&v[..m]);
            if x < best_v {
                (best_v, best_j) = (x, start + k);
            }
        },
    );
    (best_j, best_v)
}

/// The candidate of `set` with the lowest `H` ([`scan_first_min`]). `record(start, cost,
/// i_stored)`, when given, sees every chunk of candidates `start..`: their cost rates
/// (kg/s, +∞ above full load) and stored currents (A), the same whether or not it is given.
#[inline(always)]
fn lean_argmin<C: Curve>(
    lean: &SingleSearchNet<C>,
    set: &Linspace,
    factors: TorqueFactors,
    lq: f64,
    lhv: f64,
    mut record: Option<impl FnMut(usize, &[f64], &[f64])>,
) -> Option<Best<f64>> {
    // An inadmissible candidate costs +∞, a NaN never wins ([`first_min`]).
    let (best_j, best_v) = scan_first_min(
        lean,
        set,
        factors,
        #[inline(always)]
        |start, cost, i_bat, h| {
            for (h, (&cost, &i_bat)) in h.iter_mut().zip(cost.iter().zip(i_bat)) {
                *h = h_or_infinite(cost, i_bat, lq, lhv);
            }
            if let Some(record) = record.as_mut() {
                record(start, cost, i_bat);
            }
        },
    );
    (best_j != usize::MAX).then(|| Best {
        control: set.get(best_j),
        value: best_v,
        index: best_j,
    })
}

/// `H` of a candidate of cost rate `cost` (kg/s, +∞ above full load: then +∞).
#[inline(always)]
fn h_or_infinite(cost: f64, i_bat: f64, lq: f64, lhv: f64) -> f64 {
    if cost < f64::INFINITY {
        h_single(cost, i_bat, lq, lhv)
    } else {
        f64::INFINITY
    }
}

/// `H` at current `i` inside the admissible interval, `None` above full load. Always
/// inlined so that each search loop gets its own straight-line copy.
#[inline(always)]
fn h_at<C: Curve>(p: &SingleSearchNet<C>, i: f64, lambda_per_q: f64, lhv: f64) -> Option<f64> {
    p.fuel_and_charge(i)
        .map(|(m, ib)| h_single(m, ib, lambda_per_q, lhv))
}

/// The alternator current minimising `H` at one step: exhaustive search over `grid.points`
/// currents spanning the admissible interval (both bounds included), then optional
/// golden-section refinement within one grid spacing of the best node. With torque
/// factors for a grid of the same size and the whole `[0, I_alt,max]` admissible, the
/// candidates' engine torques come from their factors.
#[inline(always)]
pub fn minimise_single(
    p: &SingleNet,
    lambda1: f64,
    grid: &SearchGrid,
) -> Result<Best<f64>, Infeasible> {
    search(p, lambda1, grid, None::<fn(usize, &[f64], &[f64])>)
}

/// [`minimise_single`] (the same result, bit for bit), telling `record(start, cost_kg_per_s,
/// i_stored_a)` of the grid candidates of the admissible interval in index order
/// (increasing alternator current; cost +∞ above full load), a chunk at a time from
/// candidate `start`. With refinement on, the refined points are not recorded.
#[inline(always)]
pub fn minimise_single_recording(
    p: &SingleNet,
    lambda1: f64,
    grid: &SearchGrid,
    record: impl FnMut(usize, &[f64], &[f64]),
) -> Result<Best<f64>, Infeasible> {
    search(p, lambda1, grid, Some(record))
}

#[inline(always)]
fn search(
    p: &SingleNet,
    lambda1: f64,
    grid: &SearchGrid,
    mut record: Option<impl FnMut(usize, &[f64], &[f64])>,
) -> Result<Best<f64>, Infeasible> {
    let (lo, hi) = p.admissible()?;
    let set = Linspace::new(lo, hi, grid.points);
    let lhv = p.view.lhv;
    let lq = lambda1 / p.capacity_as();
    let factors = p.factors_for(set.n, lo, hi);
    let found = match p.lean_even() {
        Some(even) => lean_argmin(&even, &set, factors, lq, lhv, record.as_mut()),
        None => lean_argmin(&p.lean(), &set, factors, lq, lhv, record.as_mut()),
    };
    let best = match found {
        Some(b) => b,
        // `admissible` guarantees `lo` is feasible; reaching here means a limit is met only
        // at isolated points. Report the lower bound's verdict.
        None => {
            return Err(p
                .evaluate(lo)
                .err()
                .unwrap_or(Infeasible::AlternatorCurrent { i_a: lo, max_a: hi }))
        }
    };
    if grid.refine_iterations == 0 || set.n < 2 {
        return Ok(best);
    }
    let du = set.spacing();
    let lean = p.lean();
    Ok(refine_1d(
        best,
        (best.control - du).max(lo),
        (best.control + du).min(hi),
        grid.refine_iterations,
        |i| h_at(&lean, i, lq, lhv),
    ))
}
