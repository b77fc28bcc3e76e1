//! OPTI1: the offline PMP optimum of case study 1. The constant co-state λ1 is found by
//! shooting on the equivalence factor `s1 = −λ1/(U_oc(SOC0)·Q_bat)` so that ΔSOC = 0.

use crate::error::Result;
use crate::hamiltonian::lambda_from_s;
use crate::minimiser::SearchGrid;
use crate::shooting::{shoot, Outcome, ShootingSettings};
use crate::simulate::{simulate1, Run1};
use crate::single::{SearchCache1, Single};
use crate::strategy::Pmp1;
use serde::{Deserialize, Serialize};

/// Settings of OPTI1.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Opti1Settings {
    /// Step-wise search grid.
    pub grid: SearchGrid,
    /// Shooting on s1; `tolerance` is on ΔSOC as a fraction (1e-4 = 0.01 % SOC).
    pub shooting: ShootingSettings,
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
        }
    }
}

/// The solution.
#[derive(Clone, Debug, PartialEq)]
pub struct Opti1 {
    /// The chosen run, with history.
    pub run: Run1,
    /// λ1, J.
    pub lambda1: f64,
    /// s1, –.
    pub s1: f64,
    /// Residual evaluations (full passes of the cycle) used.
    pub iterations: usize,
    /// When ΔSOC(s1) jumped over zero: the other side's (s1, ΔSOC, corrected fuel kg).
    pub other_side: Option<(f64, f64, f64)>,
}

/// The PMP controller for a given `s1`.
pub fn pmp_for(net: &Single, soc0: f64, s1: f64, grid: SearchGrid) -> Pmp1 {
    let u_oc = net.battery.at(soc0).u_oc;
    Pmp1 {
        lambda1: lambda_from_s(s1, u_oc, net.battery.capacity_as),
        s1,
        grid,
    }
}

/// Solves OPTI1 from `soc0`. Builds a [`SearchCache1`] for its passes unless `net` has one.
pub fn solve_opti1(net: Single, soc0: f64, settings: &Opti1Settings) -> Result<Opti1> {
    let own;
    let net = if net.has_cache(settings.grid.points) {
        net
    } else {
        own = SearchCache1::new(net.drive, settings.grid.points);
        net.with_cache(&own)
    };
    // Every pass keeps its history, so the chosen one needs no extra pass.
    let sh = shoot(&settings.shooting, |s1| {
        let mut c = pmp_for(&net, soc0, s1, settings.grid);
        let r = simulate1(net, &mut c, soc0, true, "OPTI1")?;
        Ok((r.delta_soc(), r))
    })?;
    let lhv = net.drive.lhv_j_per_kg;
    let (chosen, other) = match sh.outcome {
        Outcome::Converged(s) => (s, None),
        Outcome::Jump { below, above } => {
            // Both sides priced at the same equivalence factor, the jump's own: the
            // comparison PMP itself makes, J + s·ΔE.
            let s = 0.5 * (below.x + above.x);
            let fb = below.payload.totals.corrected_fuel_kg(s, lhv);
            let fa = above.payload.totals.corrected_fuel_kg(s, lhv);
            if fb <= fa {
                (below, Some((above.x, above.residual, fa)))
            } else {
                (above, Some((below.x, below.residual, fb)))
            }
        }
    };
    let c = pmp_for(&net, soc0, chosen.x, settings.grid);
    Ok(Opti1 {
        run: chosen.payload,
        lambda1: c.lambda1,
        s1: chosen.x,
        iterations: sh.evaluations,
        other_side: other,
    })
}

/// Settings of OPTI2.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Opti2Settings {
    /// 2-D search grid.
    pub grid: crate::hamiltonian::SearchGrid2,
    /// Penalty weight λd, W/V² (fixed).
    pub lambda_d: f64,
    /// Inner shooting on s1 for ΔSOC; tolerance on SOC as a fraction.
    pub battery: ShootingSettings,
    /// Outer shooting on s2(0) for ΔU_c; tolerance in V.
    pub supercap: ShootingSettings,
}

/// The OPTI2 solution.
#[derive(Clone, Debug, PartialEq)]
pub struct Opti2 {
    /// The chosen run, with history.
    pub run: crate::simulate::Run2,
    /// λ1, J.
    pub lambda1: f64,
    /// λ2(0), J/V.
    pub lambda2_0: f64,
    /// s1 and s2(0).
    pub s: (f64, f64),
    /// Full passes of the cycle used.
    pub iterations: usize,
    /// Whether both tolerances were met (else the closest run found is reported).
    pub converged: bool,
}

/// The PMP2 controller for `(s1, s2(0))`.
pub fn pmp2_for(
    net: &crate::dual::Dual,
    soc0: f64,
    u_c0: f64,
    s: (f64, f64),
    st: &Opti2Settings,
) -> crate::strategy2::Pmp2 {
    let u_oc = net.battery.at(soc0).u_oc;
    crate::strategy2::Pmp2 {
        costates: crate::hamiltonian::Costates2 {
            lambda1: lambda_from_s(s.0, u_oc, net.battery.capacity_as),
            lambda2: -s.1 * u_c0 * net.supercap.capacitance_f,
            lambda_d: st.lambda_d,
        },
        s,
        grid: st.grid,
    }
}

/// Solves OPTI2 by nested shooting: for each trial `s2(0)`, the `s1` that makes ΔSOC = 0;
/// over `s2(0)`, the one that makes ΔU_c = 0. Both residuals grow with their factor.
pub fn solve_opti2(
    net: crate::dual::Dual,
    soc0: f64,
    u_c0: f64,
    st: &Opti2Settings,
) -> Result<Opti2> {
    use crate::simulate::simulate2;
    use std::cell::Cell;
    let passes = Cell::new(0usize);
    let inner = |s2: f64| -> Result<(f64, crate::simulate::Run2, bool)> {
        let sh = shoot(&st.battery, |s1| {
            passes.set(passes.get() + 1);
            let mut c = pmp2_for(&net, soc0, u_c0, (s1, s2), st);
            let r = simulate2(net, &mut c, soc0, u_c0, true, "OPTI2")?;
            Ok((r.delta_soc(), r))
        })?;
        Ok(match sh.outcome {
            Outcome::Converged(s) => (s.x, s.payload, true),
            Outcome::Jump { below, above } => {
                let pick = if below.residual.abs() <= above.residual.abs() {
                    below
                } else {
                    above
                };
                (pick.x, pick.payload, false)
            }
        })
    };
    // A trial s2(0) that lets the supercapacitor run dry (no admissible control at some
    // step) counts as the lowest possible ΔU_c: raise s2(0).
    let depleted = net.supercap.hard_min_v - u_c0 - 1.0;
    let outer = shoot(&st.supercap, |s2| match inner(s2) {
        Ok((s1, run, ok)) => Ok((run.delta_u_c(), Some((s1, run, ok)))),
        Err(crate::Error::NoAdmissibleControl { .. }) => Ok((depleted, None)),
        Err(e) => Err(e),
    })?;
    let (shot, converged) = match outer.outcome {
        Outcome::Converged(s) => (s, true),
        Outcome::Jump { below, above } => {
            if below.payload.is_some() && below.residual.abs() <= above.residual.abs() {
                (below, false)
            } else {
                (above, false)
            }
        }
    };
    let s2 = shot.x;
    let (s1, run, inner_ok) = shot.payload.ok_or_else(|| {
        crate::Error::Shooting(format!(
            "OPTI2: every s2(0) tried near {s2:.4} lets the supercapacitor run dry; the DC/DC or the supercapacitor is too small for the eSC load"
        ))
    })?;
    let c = pmp2_for(&net, soc0, u_c0, (s1, s2), st);
    Ok(Opti2 {
        run,
        lambda1: c.costates.lambda1,
        lambda2_0: c.costates.lambda2,
        s: (s1, s2),
        iterations: passes.get(),
        converged: converged && inner_ok,
    })
}
