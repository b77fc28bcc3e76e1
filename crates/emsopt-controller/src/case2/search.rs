//! Case 2's step-wise search (spec (34)): the (alternator, DC/DC) current pair that
//! minimises the step's Hamiltonian over a 2-D grid, per-axis work done once per step.

use super::plant::{DualNet, ScSide};
use crate::flows::Infeasible;
use crate::hamiltonian::{h_dual, Costates};
use crate::minimiser::{Best, DualSearchGrid, Linspace, MAX_AXIS_POINTS};

/// The control pair minimising `H_a` at one step: exhaustive search over the grid of
/// alternator × DC/DC currents spanning their admissible ranges. What depends on one
/// control only (the supercapacitor side per DC/DC current, the alternator efficiency per
/// alternator current) is computed once per step.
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
    let lhv = p.view.lhv;
    let l1q = c.lambda1 / p.limits.capacity_as;
    let l2c = c.lambda2 / p.supercap.capacitance_f;
    let pen = c.lambda_d * p.supercap.penalty(p.u_c);
    let mut best_v = f64::INFINITY;
    let mut best = (usize::MAX, 0usize);
    for i in 0..alt.len() {
        let ia = alt.get(i);
        let eta = p.view.alt_efficiency_or_one(ia);
        for (j, side) in sides.iter().enumerate().take(dc.len()) {
            let Some(side) = side else { continue };
            let v = p
                .fuel_and_charge(ia, eta, side)
                .map_or(f64::INFINITY, |(m, ib)| {
                    h_dual(m, ib, side.i_sc, l1q, l2c, pen, lhv)
                });
            if v < best_v {
                best_v = v;
                best = (i, j);
            }
        }
    }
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
