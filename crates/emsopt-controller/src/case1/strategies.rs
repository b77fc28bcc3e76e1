//! Strategies for case study 1: what sets the alternator current at each step.
//!
//! - [`Bl1`], the baseline: the alternator supplies the loads as they come;
//!   [`Bl1Voltage`], the paper's: the regulator holds the bus at a set point.
//! - [`SinglePmp`], PMP with a constant co-state λ1 (OPTI1 once λ1 comes from shooting).
//! - [`Rt1`], the causal λ-control: PMP with λ̃1 estimated online by a PI law.

use super::plant::hamiltonian_single;
use super::plant::{SingleFlows, SingleNet};
use super::search::minimise_single;
use crate::flows::Infeasible;
use crate::lambda_control::PiGains;
use crate::law::Rt1Law;
use crate::minimiser::SearchGrid;
use crate::start_stop::{pmp_mode, EngineMode, StartStop, StopChoice, StopDecision};

/// What a strategy decided at one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SingleDecision {
    /// Alternator current, A.
    pub i_alt: f64,
    /// Co-state λ1 used, J, when the strategy has one.
    pub lambda1: Option<f64>,
    /// Equivalence factor s1 used, –.
    pub s1: Option<f64>,
    /// Hamiltonian at the chosen control, W.
    pub hamiltonian: Option<f64>,
}

/// A case-1 strategy. `decide` sees only the present step and the measured SOC.
pub trait SingleController {
    /// Chooses the alternator current at step `p.k`.
    fn decide(&mut self, p: &SingleNet) -> Result<SingleDecision, Infeasible>;
    /// Told after each step, with the step's length.
    fn advance(&mut self, _p: &SingleNet, _dt: f64) {}
    /// At a step where the engine may be stopped ([`crate::start_stop`]): the engine's mode
    /// over the step. The production rule ([`StopChoice::rule`]) unless a strategy weighs it.
    fn engine_mode(
        &mut self,
        p: &SingleNet,
        c: &StopChoice<SingleFlows>,
    ) -> Result<EngineMode, Infeasible> {
        Ok(c.rule(p.soc))
    }
}

/// The PMP stop decision at co-state `lambda1` ([`pmp_mode`]): the step's Hamiltonian
/// idling at the best alternator current against those of the stopped modes, over
/// `ahead_s` seconds of standstill; the rule instead under [`StopDecision::Rule`].
pub fn pmp_engine_mode(
    p: &SingleNet,
    lambda1: f64,
    grid: &SearchGrid,
    c: &StopChoice<SingleFlows>,
    ahead_s: f64,
) -> EngineMode {
    if c.start_stop.decision == StopDecision::Rule {
        return c.rule(p.soc);
    }
    let (lhv, q) = (p.view.lhv, p.capacity_as());
    let h = |f: &SingleFlows| hamiltonian_single(f, lambda1, lhv, q);
    let h_run = minimise_single(p, lambda1, grid).ok().map(|b| b.value);
    pmp_mode(
        c.stopped,
        h_run,
        c.off.as_ref().map(h),
        c.crank.as_ref().map(h),
        ahead_s,
        p.view.step.dt_s,
    )
}

/// What a strategy may choose from at a standstill step where the engine may be stopped:
/// the crank's flows `crank` (when it keeps every limit), and staying off, allowed where it
/// keeps every limit, not at the launch, and where a crank at the next step, on the net
/// `next` gives from its flows, still keeps every limit. What [`start_stop_step`] offers the
/// controller, and what DP1 weighs.
pub fn stop_choice<'a>(
    p: &SingleNet<'a>,
    ss: &StartStop,
    standstill: crate::start_stop::Standstill,
    stopped: bool,
    next: impl Fn(&SingleFlows) -> SingleNet<'a>,
    crank: Option<SingleFlows>,
) -> StopChoice<SingleFlows> {
    StopChoice::offer(
        *ss,
        standstill,
        stopped,
        || {
            p.evaluate_off(ss, false)
                .ok()
                .filter(|f| next(f).evaluate_off(ss, true).is_ok())
        },
        crank,
    )
}

/// One closed-loop step at a standstill step where the engine may be stopped: the stopped
/// modes' flows (staying off only where a crank at the next step, on the net `next` gives
/// from this step's flows, still keeps every limit), the controller's mode, its flows,
/// and the controller advanced.
pub fn start_stop_step<'a, C: SingleController + ?Sized>(
    ctrl: &mut C,
    p: &SingleNet<'a>,
    ss: &StartStop,
    standstill: crate::start_stop::Standstill,
    stopped: bool,
    next: impl Fn(&SingleFlows) -> SingleNet<'a>,
) -> Result<(SingleDecision, SingleFlows, EngineMode), Infeasible> {
    let crank = p.evaluate_off(ss, true);
    let c = stop_choice(p, ss, standstill, stopped, next, crank.ok());
    let off = c.off;
    let mode = c.protect(ctrl.engine_mode(p, &c)?);
    let flows = match (mode, off) {
        (EngineMode::Running, _) => {
            return closed_loop_step(ctrl, p).map(|(d, f)| (d, f, mode));
        }
        (EngineMode::Off, Some(f)) => f,
        _ => crank?,
    };
    ctrl.advance(p, p.view.step.dt_s);
    Ok((SingleDecision::default(), flows, mode))
}

/// One closed-loop step of `ctrl` on `p` (the net after the previous step's current):
/// its decision, the flows the decision gives, and the controller advanced over the step.
/// The body of every loop that runs a controller: the simulation, the C ABI and the FMU.
#[inline(always)]
pub fn closed_loop_step<C: SingleController + ?Sized>(
    ctrl: &mut C,
    p: &SingleNet,
) -> Result<(SingleDecision, SingleFlows), Infeasible> {
    let d = ctrl.decide(p)?;
    let f = p.evaluate(d.i_alt)?;
    ctrl.advance(p, p.view.step.dt_s);
    Ok((d, f))
}

/// BL1: `I_alt = min(I_loads, I_alt,max)` within the admissible interval, `I_loads` the
/// loads' current with the battery idle (bus at `U_oc`).
#[derive(Clone, Copy, Debug, Default)]
pub struct Bl1;

impl SingleController for Bl1 {
    fn decide(&mut self, p: &SingleNet) -> Result<SingleDecision, Infeasible> {
        let (lo, hi) = p.admissible()?;
        Ok(SingleDecision {
            i_alt: p.alt_for_battery(0.0).clamp(lo, hi),
            ..Default::default()
        })
    }
}

/// How a baseline's alternator serves the battery bus.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum BusRule {
    /// The regulator holds the bus at a set point ([`Bl1Voltage`]): the paper's BL1.
    #[default]
    Setpoint,
    /// The alternator supplies the loads as they come, the battery idle ([`Bl1`]): the
    /// first revisions' BL1, which never recharges.
    Loads,
}

/// BL1 as the paper describes it ("BL1 tries to maintain a constant alternator voltage"):
/// the regulator holds the bus at `setpoint_v` (the step's mean voltage), the alternator
/// delivering what that takes within the admissible interval. The battery then carries
/// `I_bat = (U_src − U_sp)/R` (a charge while its source voltage is below the set point,
/// decaying as it polarises), and `I_alt = I_c + P/U_sp − I_bat`.
#[derive(Clone, Copy, Debug)]
pub struct Bl1Voltage {
    /// The bus voltage held, V.
    pub setpoint_v: f64,
}

/// The battery current (A, discharge > 0) at which the step-mean terminal voltage of
/// `bat` is `u` (V): `(U_src − u)/R`, `R` by the current's direction (that of `U_src − u`).
#[inline]
pub fn battery_current_at(bat: &crate::battery::BatteryAt, u: f64) -> f64 {
    let d = bat.u_src - u;
    d / bat.resistance(d)
}

impl SingleController for Bl1Voltage {
    fn decide(&mut self, p: &SingleNet) -> Result<SingleDecision, Infeasible> {
        let (lo, hi) = p.admissible()?;
        Ok(SingleDecision {
            i_alt: p
                .alt_for_battery(battery_current_at(&p.bat, self.setpoint_v))
                .clamp(lo, hi),
            ..Default::default()
        })
    }
}

/// PMP with a constant co-state: minimises H at every step.
#[derive(Clone, Copy, Debug)]
pub struct SinglePmp {
    /// λ1, J.
    pub lambda1: f64,
    /// s1 reported alongside (λ1 over U_oc(SOC0)·Q).
    pub s1: f64,
    /// Search grid.
    pub grid: SearchGrid,
}

impl SingleController for SinglePmp {
    #[inline(always)]
    fn decide(&mut self, p: &SingleNet) -> Result<SingleDecision, Infeasible> {
        let b = minimise_single(p, self.lambda1, &self.grid)?;
        Ok(SingleDecision {
            i_alt: b.control,
            lambda1: Some(self.lambda1),
            s1: Some(self.s1),
            hamiltonian: Some(b.value),
        })
    }

    /// Offline, the standstill's length is known ([`crate::start_stop::Standstill::remaining_s`]).
    fn engine_mode(
        &mut self,
        p: &SingleNet,
        c: &StopChoice<SingleFlows>,
    ) -> Result<EngineMode, Infeasible> {
        let ahead = c
            .standstill
            .remaining_s
            .unwrap_or(c.start_stop.expected_standstill_s);
        Ok(pmp_engine_mode(p, self.lambda1, &self.grid, c, ahead))
    }
}

/// RT1: PMP with λ̃1 from the λ-control law on the battery SOC
/// ([`crate::law::Rt1Law`]).
#[derive(Clone, Copy, Debug)]
pub struct Rt1 {
    /// The co-state law.
    pub law: Rt1Law,
    /// Search grid.
    pub grid: SearchGrid,
}

impl Rt1 {
    /// RT1 with set point `soc_sp` for a battery whose `U_oc(SOC_sp)·Q` is `u_oc·capacity_as`.
    pub fn new(gains: PiGains, soc_sp: f64, u_oc: f64, capacity_as: f64, grid: SearchGrid) -> Self {
        Rt1 {
            law: Rt1Law::new(gains, soc_sp, u_oc, capacity_as),
            grid,
        }
    }
}

impl SingleController for Rt1 {
    #[inline(always)]
    fn decide(&mut self, p: &SingleNet) -> Result<SingleDecision, Infeasible> {
        let (s, lambda1) = self.law.costate(p.soc);
        let b = minimise_single(p, lambda1, &self.grid)?;
        Ok(SingleDecision {
            i_alt: b.control,
            lambda1: Some(lambda1),
            s1: Some(s),
            hamiltonian: Some(b.value),
        })
    }

    fn advance(&mut self, p: &SingleNet, dt: f64) {
        self.law.advance(p.soc, dt);
    }

    /// Causal: the standstill ahead is the expected one, whatever the cycle holds.
    fn engine_mode(
        &mut self,
        p: &SingleNet,
        c: &StopChoice<SingleFlows>,
    ) -> Result<EngineMode, Infeasible> {
        let (_, lambda1) = self.law.costate(p.soc);
        let ahead = c.start_stop.expected_standstill_s - c.standstill.standing_s;
        Ok(pmp_engine_mode(p, lambda1, &self.grid, c, ahead))
    }
}
