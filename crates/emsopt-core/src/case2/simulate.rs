//! The forward simulation of case study 2: at every step the [`DualController`] chooses, the
//! plant answers, the state moves on; the books ([`Totals`]) always, the per-step history
//! when asked for. The loop allocates nothing when no history is kept.

use crate::case2::dual::Dual;
use crate::case2::DualFlows;
use crate::case2::{start_stop_step, DualController, DualDecision};
use crate::drive::DriveStep;
use crate::error::{Error, Result};
use crate::simulate::{as_run, EngineTrack, StopBooks, Totals};
use emsopt_controller::start_stop::EngineMode;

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
    /// The engine over the step (always running without start-stop).
    pub engine: EngineMode,
}

/// The state a case-2 run starts from, or ends in: what [`simulate_dual_range`] carries
/// from one step to the next.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DualState {
    /// SOC, fraction.
    pub soc: f64,
    /// Supercapacitor voltage U_c, V.
    pub u_c: f64,
    /// The previous step's alternator current, A (`None`: free, as at the cycle's start; it
    /// matters only with a rate limit).
    pub i_alt_prev: Option<f64>,
    /// The voltages across the battery's polarisation branches, V (0 at the cycle's start).
    pub u_p: crate::battery::PolarisationState,
    /// Start-stop: the engine stopped at the step's start.
    pub stopped: bool,
    /// Start-stop: the engine restarted in the present standstill (it may not stop again
    /// before the car has moved).
    pub cranked: bool,
}

impl DualState {
    /// The state at a cycle's start: SOC `soc` and U_c `u_c`, the rest relaxed and running.
    pub fn at(soc: f64, u_c: f64) -> Self {
        DualState {
            soc,
            u_c,
            i_alt_prev: None,
            u_p: [0.0; crate::battery::BRANCHES],
            stopped: false,
            cranked: false,
        }
    }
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
    /// The state at the end, from which a run of the following steps continues.
    pub end: DualState,
    /// Time with U_c at or outside the operating band's limits (within 1 mV), s.
    pub time_at_limits_s: f64,
    /// Per-step records, when kept.
    pub history: Option<Vec<DualRecord>>,
    /// What start-stop did, when the drive has it.
    pub start_stop: Option<StopBooks>,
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

/// Runs a case-2 strategy from `soc0` and `u_c0`.
pub fn simulate_dual<C: DualController + ?Sized>(
    net: Dual,
    ctrl: &mut C,
    soc0: f64,
    u_c0: f64,
    keep_history: bool,
) -> Result<DualRun> {
    simulate_dual_range(
        net,
        ctrl,
        0..net.len(),
        DualState::at(soc0, u_c0),
        keep_history,
    )
}

/// [`simulate_dual`] over the steps `range` only, starting there from `start`.
pub fn simulate_dual_range<C: DualController + ?Sized>(
    net: Dual,
    ctrl: &mut C,
    range: std::ops::Range<usize>,
    start: DualState,
    keep_history: bool,
) -> Result<DualRun> {
    let DualState {
        soc: soc0,
        u_c: u_c0,
        i_alt_prev,
        mut u_p,
        stopped,
        cranked,
    } = start;
    let lhv = net.drive.lhv_j_per_kg;
    let mut history = keep_history.then(|| Vec::with_capacity(range.len()));
    let mut totals = Totals::default();
    let (mut soc, mut u_c) = (soc0, u_c0);
    let mut at_limits = 0.0;
    let sc = net.supercap;
    // The previous step's alternator current, for the rate limit.
    let mut i_prev = i_alt_prev;
    let mut engine_track = EngineTrack::new(net.drive, stopped, cranked);
    for k in range.start..range.end.min(net.len()) {
        let p = net.point_at(k, soc, u_c, u_p);
        let p = i_prev.map_or(p, |i| p.after(i));
        let s = p.view.step;
        let fail = |e: crate::flows::Infeasible| {
            Error::NoAdmissibleControl {
            time_s: s.time_s,
            soc,
            strategy: None,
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
        let (d, f, engine) = match engine_track.may_stop(net.drive, k) {
            Some((ss, st)) => start_stop_step(ctrl, &p, &ss, st, engine_track.stopped, |f| {
                net.point_at(k, f.soc_next, f.u_c_next, f.u_p_next)
            })
            .map_err(fail)?,
            None => {
                let (d, f) = crate::cpu::dual_closed_loop_step(ctrl, &p).map_err(fail)?;
                (d, f, EngineMode::Running)
            }
        };
        engine_track.ran(net.drive, s, f.u_bat, engine, |ss| p.cranking_voltage(ss));
        totals.add2(&as_run(s, engine), &f, lhv);
        if u_c <= sc.voltage_min_v + 1e-3 || u_c >= sc.voltage_max_v - 1e-3 {
            at_limits += s.dt_s;
        }
        if let Some(h) = history.as_mut() {
            h.push(DualRecord {
                soc,
                u_c,
                decision: d,
                flows: f,
                engine,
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
        end: DualState {
            soc,
            u_c,
            i_alt_prev: i_prev,
            u_p,
            stopped: engine_track.stopped,
            cranked: engine_track.cranked,
        },
        time_at_limits_s: at_limits,
        history,
        start_stop: engine_track.books,
    })
}
