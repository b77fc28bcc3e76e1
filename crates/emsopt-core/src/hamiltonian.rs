//! The problem side of PMP for case study 1: the Hamiltonian (spec (23))
//!
//! `H = P_fuel(T_ice, ω_ice) + λ1·(−I_bat / Q_bat)`  [W]
//!
//! and its minimisation over the admissible alternator currents of one step. With the
//! equivalence factor `s1 = −λ1 / (U_oc·Q_bat)` (45), `H = P_fuel + s1·U_oc·I_bat`: fuel
//! power plus battery inner power priced in fuel.

use crate::minimiser::{argmin, refine_1d, Best, Linspace, SearchGrid};
use crate::single::{Flows1, Infeasible, Point1};

/// `H = Q_lhv·ṁ_fuel − λ1·I_bat/Q_bat`, W.
#[inline]
pub fn hamiltonian1(flows: &Flows1, lambda1: f64, lhv: f64, capacity_as: f64) -> f64 {
    h1(flows.fuel_rate, flows.i_bat, lambda1 / capacity_as, lhv)
}

/// `H` from the fuel rate, battery current and `λ1/Q_bat`: the arithmetic shared by
/// [`hamiltonian1`] and the search, so both give the same bits.
#[inline(always)]
fn h1(fuel_rate: f64, i_bat: f64, lambda_per_q: f64, lhv: f64) -> f64 {
    lhv * fuel_rate - lambda_per_q * i_bat
}

/// `λ1` for an equivalence factor `s1` at open-circuit voltage `u_oc`: `λ1 = −s1·U_oc·Q`.
#[inline]
pub fn lambda_from_s(s1: f64, u_oc: f64, capacity_as: f64) -> f64 {
    -s1 * u_oc * capacity_as
}

/// `s1 = −λ1 / (U_oc·Q)`.
#[inline]
pub fn s_from_lambda(lambda1: f64, u_oc: f64, capacity_as: f64) -> f64 {
    -lambda1 / (u_oc * capacity_as)
}

/// `H` at current `i` inside the admissible interval, `None` above full load. Always
/// inlined so that each search loop gets its own straight-line copy.
#[inline(always)]
fn h_at(p: &Point1, i: f64, lambda_per_q: f64, lhv: f64) -> Option<f64> {
    p.fuel_and_battery(i)
        .map(|(m, ib)| h1(m, ib, lambda_per_q, lhv))
}

/// The alternator current minimising `H` at one step: exhaustive search over `grid.points`
/// currents spanning the admissible interval (both bounds included), then optional
/// golden-section refinement within one grid spacing of the best node.
#[inline]
pub fn minimise1(p: &Point1, lambda1: f64, grid: &SearchGrid) -> Result<Best<f64>, Infeasible> {
    let (lo, hi) = p.admissible()?;
    let set = Linspace::new(lo, hi, grid.points);
    let lhv = p.view.lhv;
    let lq = lambda1 / p.capacity_as();
    // Two closure literals, not one shared closure: each call site gets its own type, so
    // the compiler inlines the evaluation into the search loop.
    let best = match argmin(&set, |i| h_at(p, i, lq, lhv)) {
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
    Ok(refine_1d(
        best,
        (best.control - du).max(lo),
        (best.control + du).min(hi),
        grid.refine_iterations,
        |i| h_at(p, i, lq, lhv),
    ))
}
