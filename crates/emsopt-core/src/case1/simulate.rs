//! The forward simulation of case study 1: at every step the [`SingleController`] chooses, the
//! plant answers, the state moves on; the books ([`Totals`]) always, the per-step history
//! when asked for. The loop allocates nothing when no history is kept.

use crate::case1::single::Single;
use crate::case1::SingleFlows;
use crate::case1::{start_stop_step, SingleController, SingleDecision};
use crate::drive::DriveStep;
use crate::error::{Error, Result};
use crate::simulate::{as_run, EngineTrack, StopBooks, Totals};
use emsopt_controller::start_stop::EngineMode;

impl Totals {
    pub(crate) fn add1(&mut self, s: &DriveStep, f: &SingleFlows, lhv: f64) {
        self.add_bus(s, &f.bus(), lhv);
    }
}

/// One recorded step of a case-1 run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SingleRecord {
    /// SOC at the start of the step.
    pub soc: f64,
    /// The strategy's decision.
    pub decision: SingleDecision,
    /// The plant's flows.
    pub flows: SingleFlows,
    /// The engine over the step (always running without start-stop).
    pub engine: EngineMode,
}

/// A finished case-1 run.
#[derive(Clone, Debug, PartialEq)]
pub struct SingleRun {
    /// Totals.
    pub totals: Totals,
    /// Initial SOC, fraction.
    pub soc_start: f64,
    /// Final SOC, fraction.
    pub soc_end: f64,
    /// Per-step records, when kept.
    pub history: Option<Vec<SingleRecord>>,
    /// What start-stop did, when the drive has it.
    pub start_stop: Option<StopBooks>,
}

impl SingleRun {
    /// `SOC(T) − SOC(0)`, fraction.
    pub fn delta_soc(&self) -> f64 {
        self.soc_end - self.soc_start
    }
}

/// Runs `ctrl` over the drive from `soc0`.
pub fn simulate_single<C: SingleController + ?Sized>(
    net: Single,
    ctrl: &mut C,
    soc0: f64,
    keep_history: bool,
) -> Result<SingleRun> {
    let lhv = net.drive.lhv_j_per_kg;
    let mut history = keep_history.then(|| Vec::with_capacity(net.len()));
    let mut totals = Totals::default();
    let mut soc = soc0;
    // The battery's polarisation, relaxed at the start.
    let mut u_p = [0.0; crate::battery::BRANCHES];
    // The previous step's alternator current, for the rate limit (free at the first step).
    let mut i_prev: Option<f64> = None;
    let mut engine_track = EngineTrack::new(net.drive, false, false);
    for k in 0..net.len() {
        let p = net.point_at(k, soc, u_p);
        let p = i_prev.map_or(p, |i| p.after(i));
        let s = p.view.step;
        let fail = |e: crate::flows::Infeasible| Error::NoAdmissibleControl {
            time_s: s.time_s,
            soc,
            strategy: None,
            problem: format!(
                "{e} (SOC {:.3} %, loads {:.1} W + {:.1} A, alternator limit {:.1} A)",
                soc * 100.0,
                p.p_loads,
                p.i_loads,
                s.i_alt_max
            ),
        };
        let (d, f, engine) = match engine_track.may_stop(net.drive, k) {
            Some((ss, st)) => start_stop_step(ctrl, &p, &ss, st, engine_track.stopped, |f| {
                net.point_at(k, f.soc_next, f.u_p_next)
            })
            .map_err(fail)?,
            None => {
                let (d, f) = crate::cpu::single_closed_loop_step(ctrl, &p).map_err(fail)?;
                (d, f, EngineMode::Running)
            }
        };
        engine_track.ran(net.drive, s, f.u_bat, engine, |ss| p.cranking_voltage(ss));
        totals.add1(&as_run(s, engine), &f, lhv);
        if let Some(h) = history.as_mut() {
            h.push(SingleRecord {
                soc,
                decision: d,
                flows: f,
                engine,
            });
        }
        soc = f.soc_next;
        u_p = f.u_p_next;
        i_prev = Some(f.i_alt);
    }
    Ok(SingleRun {
        totals,
        soc_start: soc0,
        soc_end: soc,
        history,
        start_stop: engine_track.books,
    })
}
