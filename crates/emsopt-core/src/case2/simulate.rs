//! The forward simulation of case study 2: at every step the [`DualController`] chooses, the
//! plant answers, the state moves on; the books ([`Totals`]) always, the per-step history
//! when asked for. The loop allocates nothing when no history is kept.

use crate::case2::dual::Dual;
use crate::case2::DualFlows;
use crate::case2::{DualController, DualDecision};
use crate::drive::DriveStep;
use crate::error::{Error, Result};
use crate::simulate::Totals;

impl Totals {
    pub(crate) fn add2(&mut self, s: &DriveStep, f: &DualFlows, lhv: f64) {
        let dt = s.dt_s;
        self.add_bus(s, &f.bus(), lhv);
        // The mid-step voltage: exactly ½·C·(U_c,next² − U_c²) for the step's constant current.
        self.supercap_j += -(0.5 * (f.u_c + f.u_c_next)) * f.i_sc * dt;
        self.supercap_dcdc_loss_j += (f.p_sc_loss + f.p_dc_in - f.p_dc_out) * dt;
        self.dcdc_in_j += f.p_dc_in * dt;
        if f.fuel_rate == 0.0 {
            self.dcdc_in_cut_j += f.p_dc_in * dt;
        }
    }
}

/// One recorded step of a case-2 run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DualRecord {
    /// SOC at the start of the step.
    pub soc: f64,
    /// U_c at the start of the step, V.
    pub u_c: f64,
    /// The strategy's decision.
    pub decision: DualDecision,
    /// The plant's flows.
    pub flows: DualFlows,
}

/// A finished case-2 run.
#[derive(Clone, Debug, PartialEq)]
pub struct DualRun {
    /// Totals (with the supercapacitor terms).
    pub totals: Totals,
    /// Initial SOC, fraction.
    pub soc_start: f64,
    /// Final SOC, fraction.
    pub soc_end: f64,
    /// Initial U_c, V.
    pub u_c_start: f64,
    /// Final U_c, V.
    pub u_c_end: f64,
    /// The last step's alternator current, A (`None` for an empty range).
    pub i_alt_end: Option<f64>,
    /// The voltages across the battery's polarisation branches at the end, V (0 without).
    pub u_p_end: crate::battery::PolarisationState,
    /// Time with U_c at or outside the operating band's limits (within 1 mV), s.
    pub time_at_limits_s: f64,
    /// Per-step records, when kept.
    pub history: Option<Vec<DualRecord>>,
}

impl DualRun {
    /// `SOC(T) − SOC(0)`, fraction.
    pub fn delta_soc(&self) -> f64 {
        self.soc_end - self.soc_start
    }

    /// `U_c(T) − U_c(0)`, V.
    pub fn delta_u_c(&self) -> f64 {
        self.u_c_end - self.u_c_start
    }
}

/// Runs a case-2 strategy from `soc0` and `u_c0`. `name` only labels errors.
pub fn simulate_dual<C: DualController + ?Sized>(
    net: Dual,
    ctrl: &mut C,
    soc0: f64,
    u_c0: f64,
    keep_history: bool,
    name: &str,
) -> Result<DualRun> {
    simulate_dual_range(
        net,
        ctrl,
        0..net.len(),
        (soc0, u_c0, None, [0.0; crate::battery::BRANCHES]),
        keep_history,
        name,
    )
}

/// [`simulate_dual`] over the steps `range` only, starting there from `(SOC, U_c, the previous
/// step's alternator current, U_p)` (`None`: free, as at the cycle's start; it matters only
/// with a rate limit; `U_p` the battery's polarisation, 0 at the cycle's start).
pub fn simulate_dual_range<C: DualController + ?Sized>(
    net: Dual,
    ctrl: &mut C,
    range: std::ops::Range<usize>,
    start: (f64, f64, Option<f64>, crate::battery::PolarisationState),
    keep_history: bool,
    name: &str,
) -> Result<DualRun> {
    let (soc0, u_c0, i_alt_prev, mut u_p) = start;
    let lhv = net.drive.lhv_j_per_kg;
    let mut history = keep_history.then(|| Vec::with_capacity(range.len()));
    let mut totals = Totals::default();
    let (mut soc, mut u_c) = (soc0, u_c0);
    let mut at_limits = 0.0;
    let sc = net.supercap;
    // The previous step's alternator current, for the rate limit.
    let mut i_prev = i_alt_prev;
    for k in range.start..range.end.min(net.len()) {
        let p = net.point_at(k, soc, u_c, u_p);
        let p = i_prev.map_or(p, |i| p.after(i));
        let s = p.view.step;
        let fail = |e: crate::flows::Infeasible| {
            Error::NoAdmissibleControl {
            time_s: s.time_s,
            soc,
            strategy: name.to_string(),
            problem: format!(
                "{e} (SOC {:.3} %, U_c {:.3} V, eSC {:.1} W + {:.1} A, aux {:.1} W + {:.1} A, alternator limit {:.1} A)",
                soc * 100.0,
                u_c,
                s.p_esc_w,
                s.i_esc,
                s.p_aux_w,
                s.i_aux,
                s.i_alt_max
            ),
        }
        };
        let (d, f) = crate::cpu::dual_closed_loop_step(ctrl, &p).map_err(fail)?;
        totals.add2(s, &f, lhv);
        if u_c <= sc.voltage_min_v + 1e-3 || u_c >= sc.voltage_max_v - 1e-3 {
            at_limits += s.dt_s;
        }
        if let Some(h) = history.as_mut() {
            h.push(DualRecord {
                soc,
                u_c,
                decision: d,
                flows: f,
            });
        }
        soc = f.soc_next;
        i_prev = Some(f.i_alt);
        u_c = f.u_c_next;
        u_p = f.u_p_next;
    }
    Ok(DualRun {
        totals,
        soc_start: soc0,
        soc_end: soc,
        u_c_start: u_c0,
        u_c_end: u_c,
        i_alt_end: i_prev,
        u_p_end: u_p,
        time_at_limits_s: at_limits,
        history,
    })
}
