//! The problem side of PMP for case study 1: the Hamiltonian (spec (23))
//!
//! `H = P_fuel(T_ice, ω_ice) + λ1·(−I_bat / Q_bat)`  [W]
//!
//! and its minimisation over the admissible alternator currents of one step. With the
//! equivalence factor `s1 = −λ1 / (U_oc·Q_bat)` (45), `H = P_fuel + s1·U_oc·I_bat`: fuel
//! power plus battery inner power priced in fuel.

use crate::dual::{Flows2, Point2, ScSide};
use crate::minimiser::Linspace;
use crate::single::{Flows1, Infeasible};
pub use emsopt_controller::search::minimise1;
use serde::{Deserialize, Serialize};

/// `H = Q_lhv·ṁ_fuel − λ1·I_bat/Q_bat`, W.
#[inline]
pub fn hamiltonian1(flows: &Flows1, lambda1: f64, lhv: f64, capacity_as: f64) -> f64 {
    h1(flows.fuel_rate, flows.i_bat, lambda1 / capacity_as, lhv)
}

use emsopt_controller::hamiltonian::{h1, h2};
pub use emsopt_controller::hamiltonian::{lambda_from_s, s_from_lambda};

/// The co-states of case study 2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Costates2 {
    /// λ1 (battery), J.
    pub lambda1: f64,
    /// λ2 (supercapacitor), J/V.
    pub lambda2: f64,
    /// λd, weight of the penalty Θ, W/V².
    pub lambda_d: f64,
}

/// The augmented Hamiltonian (34), W:
/// `H_a = P_fuel − λ1·I_bat/Q_bat − λ2·I_sc/C_sc + λd·Θ(U_c)`.
#[inline]
pub fn hamiltonian2(
    f: &Flows2,
    c: &Costates2,
    lhv: f64,
    capacity_as: f64,
    capacitance_f: f64,
    theta: f64,
) -> f64 {
    h2(
        f.fuel_rate,
        f.i_bat,
        f.i_sc,
        c.lambda1 / capacity_as,
        c.lambda2 / capacitance_f,
        c.lambda_d * theta,
        lhv,
    )
}

/// Grid of the 2-D search. The default 31 × 16 (5 A × 4 A steps on the default components)
/// gives RT2's fuel within 0.01 % of a 61 × 31 grid on the default scenario.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SearchGrid2 {
    /// Alternator currents per step, both bounds included (2..=256).
    pub alt_points: usize,
    /// DC/DC output currents per step, both bounds included (2..=256).
    pub dc_points: usize,
}

impl Default for SearchGrid2 {
    fn default() -> Self {
        SearchGrid2 {
            alt_points: 31,
            dc_points: 16,
        }
    }
}

/// Largest number of points per axis of the 2-D search (its per-step tables live on the
/// stack).
pub const MAX_AXIS_POINTS: usize = 256;

/// The control pair minimising `H_a` at one step: exhaustive search over the grid of
/// alternator × DC/DC currents spanning their admissible ranges. What depends on one
/// control only (the supercapacitor side per DC/DC current, the alternator efficiency per
/// alternator current) is computed once per step.
pub fn minimise2(
    p: &Point2,
    c: &Costates2,
    grid: &SearchGrid2,
) -> Result<crate::minimiser::Best<[f64; 2]>, Infeasible> {
    let (dlo, dhi) = p.dc_range()?;
    let s = p.view.step;
    let na = grid.alt_points.clamp(2, MAX_AXIS_POINTS);
    let nd = grid.dc_points.clamp(2, MAX_AXIS_POINTS);
    let alt = Linspace::new(0.0, s.i_alt_max, na);
    let dc = Linspace::new(dlo, dhi, nd);
    use crate::minimiser::ControlSet;
    let mut sides = [ScSide::default(); MAX_AXIS_POINTS];
    for (j, side) in sides.iter_mut().enumerate().take(dc.len()) {
        *side = p.sc_side(dc.get(j));
    }
    let plant = p.plant();
    let lhv = p.view.lhv;
    let l1q = c.lambda1 / plant.battery.capacity_as;
    let l2c = c.lambda2 / plant.supercap.capacitance_f;
    let pen = c.lambda_d * plant.supercap.penalty(p.u_c);
    let mut best_v = f64::INFINITY;
    let mut best = (usize::MAX, 0usize);
    for i in 0..alt.len() {
        let ia = alt.get(i);
        let eta = p.view.alt_efficiency_or_one(ia);
        for (j, side) in sides.iter().enumerate().take(dc.len()) {
            let v = p
                .fuel_and_battery(ia, eta, side)
                .map_or(f64::INFINITY, |(m, ib)| {
                    h2(m, ib, side.i_sc, l1q, l2c, pen, lhv)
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
    Ok(crate::minimiser::Best {
        control: [alt.get(best.0), dc.get(best.1)],
        value: best_v,
        index: best.0 * dc.len() + best.1,
    })
}
