//! OPTI1: the offline PMP optimum of case study 1. The constant co-state λ1 is found by
//! shooting on the equivalence factor `s1 = −λ1/(U_oc(SOC0)·Q_bat)` so that ΔSOC = 0.

use crate::error::Result;
use crate::hamiltonian::lambda_from_s;
use crate::minimiser::SearchGrid;
use crate::shooting::{shoot, Outcome, ShootingSettings};
use crate::simulate::{simulate1, Run1};
use crate::single::Single;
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
    /// λ1, W.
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

/// Solves OPTI1 from `soc0`.
pub fn solve_opti1(net: Single, soc0: f64, settings: &Opti1Settings) -> Result<Opti1> {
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
