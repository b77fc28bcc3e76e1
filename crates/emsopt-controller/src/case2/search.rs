//! Case 2's step-wise search (spec (34)): the (alternator, DC/DC) current pair that
//! minimises the step's Hamiltonian over a 2-D grid, per-axis work done once per step.

use super::plant::{AltAxis, AltScan, DualNet, DualSearchNet, ScSide};
use crate::flows::Infeasible;
use crate::hamiltonian::{h_dual, Costates};
use crate::minimiser::{first_min_of, Best, DualSearchGrid, Linspace, MAX_AXIS_POINTS};
use crate::table::Curve;

/// The control pair minimising `H_a` at one step: exhaustive search over the grid of
/// alternator × DC/DC currents spanning their admissible ranges. What depends on one
/// control only (the supercapacitor side per DC/DC current, the alternator efficiency per
/// alternator current) is computed once per step.
#[inline(always)]
pub fn minimise_dual(
    p: &DualNet,
    c: &Costates,
    grid: &DualSearchGrid,
) -> Result<Best<[f64; 2]>, Infeasible> {
    let (dlo, dhi) = p.dc_range()?;
    let na = grid.alt_points.clamp(2, MAX_AXIS_POINTS);
    let nd = grid.dc_points.clamp(2, MAX_AXIS_POINTS);
    let (alo, ahi) = p.alt_range();
    let alt = Linspace::new(alo, ahi, na);
    let dc = Linspace::new(dlo, dhi, nd);
    let mut sides = [None::<ScSide>; MAX_AXIS_POINTS];
    for (j, side) in sides.iter_mut().enumerate().take(dc.len()) {
        *side = p.sc_side(dc.get(j));
    }
    let axis = AltAxis::new(&p.view, &alt);
    let prices = Prices {
        l1q: c.lambda1 / p.limits.capacity_as,
        l2c: c.lambda2 / p.supercap.capacitance_f,
        pen: c.lambda_d * p.supercap.penalty(p.u_c),
        lhv: p.view.lhv,
    };
    let sides = &sides[..dc.len()];
    let (best_v, best) = match p.lean_even() {
        Some(even) => lean_argmin(&even, &axis, sides, &prices),
        None => lean_argmin(&p.lean(), &axis, sides, &prices),
    };
    if best.0 == usize::MAX {
        return Err(p
            .evaluate([0.0, dlo])
            .err()
            .unwrap_or(Infeasible::DcdcCurrent {
                i_a: dlo,
                max_a: dhi,
            }));
    }
    Ok(Best {
        control: [alt.get(best.0), dc.get(best.1)],
        value: best_v,
        index: best.0 * dc.len() + best.1,
    })
}

/// The co-states as the Hamiltonian's prices: `λ₁/Q`, `λ₂/C`, the penalty term, `Q_lhv`.
struct Prices {
    l1q: f64,
    l2c: f64,
    pen: f64,
    lhv: f64,
}

/// The pair `(alternator index, DC/DC index)` of lowest `H` and its value; ties keep the
/// first in alternator-outermost order (so the order of evaluation does not matter), a
/// NaN never wins; `usize::MAX` when none is admissible.
#[inline(always)]
fn lean_argmin<C: Curve>(
    lean: &DualSearchNet<C>,
    alt: &AltAxis,
    sides: &[Option<ScSide>],
    c: &Prices,
) -> (f64, (usize, usize)) {
    let mut best_v = f64::INFINITY;
    let mut best = (usize::MAX, 0usize);
    let mut out = AltScan::default();
    let n = alt.n.min(MAX_AXIS_POINTS);
    for (j, side) in sides.iter().enumerate() {
        let Some(side) = side else { continue };
        lean.scan(alt, side, &mut out);
        let h_of = |fuel: f64, stored: f64| {
            if fuel < f64::INFINITY {
                h_dual(fuel, stored, side.i_sc, c.l1q, c.l2c, c.pen, c.lhv)
            } else {
                f64::INFINITY
            }
        };
        let h_at = |i: usize| h_of(out.fuel[i], out.stored[i]);
        let (i, v) = first_min_of(
            n,
            #[inline(always)]
            |start, h| {
                let (fuel, stored) = (&out.fuel[start..], &out.stored[start..]);
                for ((h, &fuel), &stored) in h.iter_mut().zip(fuel).zip(stored) {
                    *h = h_of(fuel, stored);
                }
            },
        );
        if v < best_v || (v == best_v && i < best.0) {
            best_v = v;
            best = (i, j);
        } else if v == f64::INFINITY && best_v == f64::INFINITY {
            // No candidate of this DC/DC current is admissible. Taken one by one, the first
            // +∞ ties the best so far while that is +∞ too, and is kept when it lies before
            // it: so is it here, to the same bits as that loop.
            if let Some(i) = (0..n).find(|&i| h_at(i) == f64::INFINITY) {
                if i < best.0 {
                    best = (i, j);
                }
            }
        }
    }
    (best_v, best)
}
