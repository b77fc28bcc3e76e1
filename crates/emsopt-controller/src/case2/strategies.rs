//! Strategies for case study 2: what sets the alternator and DC/DC currents.
//!
//! - [`Bl2`], the baseline: the alternator supplies the battery bus as in BL1; a
//!   hysteresis rule charges the supercapacitor at a fixed DC/DC current.
//! - [`DualPmp`], PMP with constant λ1, λ2 following `dλ2/dt = −∂H_a/∂U_c` (44), penalty λd
//!   (OPTI2 once λ1(0), λ2(0) come from shooting).
//! - [`Rt2`], two λ-control loops, on the battery SOC and on the supercapacitor state.

use super::plant::hamiltonian_dual;
use super::plant::{DualFlows, DualNet};
use super::search::minimise_dual;
use crate::flows::Infeasible;
use crate::hamiltonian::Costates;
use crate::lambda_control::{LambdaControl, PiGains};
use crate::law::{CeilingTerm, ReserveTerm, Rt2Law};
use crate::minimiser::DualSearchGrid;
use crate::start_stop::{pmp_mode, EngineMode, Standstill, StartStop, StopChoice, StopDecision};
#[cfg(feature = "serde")]
use serde::{Deserialize, Serialize};

/// What a case-2 strategy decided at one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DualDecision {
    /// Alternator current, A.
    pub i_alt: f64,
    /// DC/DC output current, A.
    pub i_dc: f64,
    /// λ1 used, J.
    pub lambda1: Option<f64>,
    /// λ2 used, J/V.
    pub lambda2: Option<f64>,
    /// s1 used.
    pub s1: Option<f64>,
    /// s2 used.
    pub s2: Option<f64>,
    /// H_a at the chosen controls, W.
    pub hamiltonian: Option<f64>,
}

/// A case-2 strategy: sees the present step and the measured SOC and U_c.
pub trait DualController {
    /// Chooses the controls at step `p.k`.
    fn decide(&mut self, p: &DualNet) -> Result<DualDecision, Infeasible>;
    /// Told after each step with the decision's flows.
    fn advance(&mut self, _p: &DualNet, _f: &DualFlows, _dt: f64) {}
    /// At a step where the engine may be stopped ([`crate::start_stop`]): the engine's mode
    /// over the step. The production rule ([`StopChoice::rule`]) unless a strategy weighs it.
    fn engine_mode(
        &mut self,
        p: &DualNet,
        c: &StopChoice<DualFlows>,
    ) -> Result<EngineMode, Infeasible> {
        Ok(c.rule(p.soc))
    }
}

/// The PMP stop decision at co-states `c` ([`pmp_mode`]): the step's Hamiltonian idling
/// at the best control pair against those of the stopped modes, over `ahead_s` seconds of
/// standstill; the rule instead under [`StopDecision::Rule`].
pub fn pmp_engine_mode(
    p: &DualNet,
    c: &Costates,
    grid: &DualSearchGrid,
    choice: &StopChoice<DualFlows>,
    ahead_s: f64,
) -> EngineMode {
    if choice.start_stop.decision == StopDecision::Rule {
        return choice.rule(p.soc);
    }
    let sc = p.supercap;
    let theta = sc.penalty(p.u_c);
    let h = |f: &DualFlows| {
        hamiltonian_dual(
            f,
            c,
            p.view.lhv,
            p.limits.capacity_as,
            sc.capacitance_f,
            theta,
        )
    };
    let h_run = minimise_dual(p, c, grid).ok().map(|b| b.value);
    pmp_mode(
        choice.stopped,
        h_run,
        choice.off.as_ref().map(h),
        choice.crank.as_ref().map(h),
        ahead_s,
        p.view.step.dt_s,
    )
}

/// What a strategy may choose from at a standstill step where the engine may be stopped
/// (as [`crate::case1::stop_choice`]): the crank's flows `crank`, and staying off where it
/// keeps every limit, not at the launch, and where a crank at the next step, on the net
/// `next` gives from its flows, still keeps every limit.
pub fn stop_choice<'a>(
    p: &DualNet<'a>,
    ss: &StartStop,
    standstill: Standstill,
    stopped: bool,
    next: impl Fn(&DualFlows) -> DualNet<'a>,
    crank: Option<DualFlows>,
) -> StopChoice<DualFlows> {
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

/// One closed-loop step at a standstill step where the engine may be stopped (as
/// [`crate::case1::start_stop_step`]): the stopped modes' flows (staying off only where a
/// crank at the next step, on the net `next` gives from this step's flows, still keeps
/// every limit), the controller's mode, its flows, and the controller advanced with them.
pub fn start_stop_step<'a, C: DualController + ?Sized>(
    ctrl: &mut C,
    p: &DualNet<'a>,
    ss: &StartStop,
    standstill: Standstill,
    stopped: bool,
    next: impl Fn(&DualFlows) -> DualNet<'a>,
) -> Result<(DualDecision, DualFlows, EngineMode), Infeasible> {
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
    ctrl.advance(p, &flows, p.view.step.dt_s);
    Ok((DualDecision::default(), flows, mode))
}

/// One closed-loop step of `ctrl` on `p` (the net after the previous step's current):
/// its decision, the flows the decision gives, and the controller advanced over the step
/// with them. The body of every loop that runs a controller: the simulation, OPTI2's
/// pieces, the C ABI and the FMU.
#[inline(always)]
pub fn closed_loop_step<C: DualController + ?Sized>(
    ctrl: &mut C,
    p: &DualNet,
) -> Result<(DualDecision, DualFlows), Infeasible> {
    let d = ctrl.decide(p)?;
    let f = p.evaluate([d.i_alt, d.i_dc])?;
    ctrl.advance(p, &f, p.view.step.dt_s);
    Ok((d, f))
}

/// Settings of BL2.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct Bl2Settings {
    /// Start charging below this supercapacitor voltage, V.
    pub charge_below_v: f64,
    /// Stop charging above this voltage, V.
    pub stop_above_v: f64,
    /// DC/DC output current while charging, A.
    pub charge_current_a: f64,
    /// How the alternator serves the battery bus: held at `setpoint_v`, as BL1 at its set
    /// point ([`crate::case1::Bl1Voltage`]), or supplying the bus load as it comes
    /// ([`crate::case1::BusRule::Loads`], the first revisions' BL2).
    pub rule: crate::case1::BusRule,
    /// The battery bus's set point, V (ASSUMED 14.3 V, as BL1's).
    pub setpoint_v: f64,
}

impl Default for Bl2Settings {
    fn default() -> Self {
        Bl2Settings {
            charge_below_v: 15.7,
            stop_above_v: 15.95,
            charge_current_a: 30.0,
            rule: crate::case1::BusRule::Setpoint,
            setpoint_v: 14.3,
        }
    }
}

/// BL2: hysteresis on U_c for the DC/DC; BL1's rule for the alternator on the battery bus.
#[derive(Clone, Copy, Debug)]
pub struct Bl2 {
    /// Settings.
    pub settings: Bl2Settings,
    charging: bool,
}

impl Bl2 {
    /// A baseline that starts not charging.
    pub fn new(settings: Bl2Settings) -> Self {
        Bl2 {
            settings,
            charging: false,
        }
    }
}

impl DualController for Bl2 {
    fn decide(&mut self, p: &DualNet) -> Result<DualDecision, Infeasible> {
        let st = self.settings;
        if p.u_c < st.charge_below_v {
            self.charging = true;
        } else if p.u_c > st.stop_above_v {
            self.charging = false;
        }
        let (lo, hi) = p.dc_range()?;
        let i_dc = if self.charging {
            st.charge_current_a
        } else {
            0.0
        }
        .clamp(lo, hi);
        // The battery-bus load, with the powers drawn at the battery's source voltage (an
        // estimate: the battery stays near idle), or at the set point with the battery's
        // current there. If the supercapacitor cannot deliver the eSC,
        // `largest_admissible_alt` below meets the limit and the step says so.
        let p_dc_in = p.sc_side(i_dc).map_or(0.0, |side| side.p_dc_in);
        let s = p.view.step;
        let demand = match st.rule {
            crate::case1::BusRule::Loads => s.i_aux + (s.p_aux_w + p_dc_in) / p.bat.u_src,
            crate::case1::BusRule::Setpoint => {
                let u = st.setpoint_v;
                // The set point's battery current, no stronger a charge than the battery
                // takes or its SOC ceiling leaves room for; the bus then at that current's
                // voltage.
                let b = &p.limits;
                let room =
                    (b.soc_max - p.soc).max(0.0) * b.capacity_as / (s.dt_s * b.charge_efficiency);
                let i_bat = crate::case1::strategies::battery_current_at(&p.bat, u)
                    .max(b.current_min_at(&p.bat))
                    .max(-room);
                s.i_aux + (s.p_aux_w + p_dc_in) / p.bat.voltage(i_bat) - i_bat
            }
        };
        // As BL1: the alternator takes the bus load as far as it and the engine can.
        let (alo, ahi) = p.alt_range();
        let i_alt = p.largest_admissible_alt(demand.clamp(alo, ahi.max(alo)), i_dc);
        Ok(DualDecision {
            i_alt,
            i_dc,
            ..Default::default()
        })
    }
}

/// PMP for case 2: λ1 constant, λ2 integrated along the run, penalty weight λd.
#[derive(Clone, Copy, Debug)]
pub struct DualPmp {
    /// Co-states; `lambda2` is the running value.
    pub costates: Costates,
    /// s1 and s2(0) reported alongside.
    pub s: (f64, f64),
    /// Search grid.
    pub grid: DualSearchGrid,
}

impl DualController for DualPmp {
    #[inline(always)]
    fn decide(&mut self, p: &DualNet) -> Result<DualDecision, Infeasible> {
        let b = minimise_dual(p, &self.costates, &self.grid)?;
        let sc = p.supercap;
        Ok(DualDecision {
            i_alt: b.control[0],
            i_dc: b.control[1],
            lambda1: Some(self.costates.lambda1),
            lambda2: Some(self.costates.lambda2),
            s1: Some(self.s.0),
            s2: Some(-self.costates.lambda2 / (p.u_c * sc.capacitance_f)),
            hamiltonian: Some(b.value),
        })
    }

    fn advance(&mut self, p: &DualNet, f: &DualFlows, dt: f64) {
        let c = &mut self.costates;
        c.lambda2 -= dt * p.dh_du_c(f, c);
    }

    /// Offline, the standstill's length is known ([`Standstill::remaining_s`]).
    fn engine_mode(
        &mut self,
        p: &DualNet,
        c: &StopChoice<DualFlows>,
    ) -> Result<EngineMode, Infeasible> {
        let ahead = c
            .standstill
            .remaining_s
            .unwrap_or(c.start_stop.expected_standstill_s);
        Ok(pmp_engine_mode(p, &self.costates, &self.grid, c, ahead))
    }
}

/// RT2: one λ-control loop on SOC for λ1, one on the supercapacitor state SOC_sc for λ2.
#[derive(Clone, Copy, Debug)]
pub struct Rt2 {
    /// The co-state law ([`crate::law::Rt2Law`]).
    pub law: Rt2Law,
    /// Penalty weight λd.
    pub lambda_d: f64,
    /// Search grid.
    pub grid: DualSearchGrid,
}

impl DualController for Rt2 {
    #[inline(always)]
    fn decide(&mut self, p: &DualNet) -> Result<DualDecision, Infeasible> {
        let sc = p.supercap;
        let e = self.law.costates(p.soc, sc.soc(p.u_c));
        let (s1, s2) = (e.s1, e.s2);
        let c = Costates {
            lambda1: e.lambda1,
            lambda2: e.lambda2,
            lambda_d: self.lambda_d,
        };
        let b = minimise_dual(p, &c, &self.grid)?;
        Ok(DualDecision {
            i_alt: b.control[0],
            i_dc: b.control[1],
            lambda1: Some(c.lambda1),
            lambda2: Some(c.lambda2),
            s1: Some(s1),
            s2: Some(s2),
            hamiltonian: Some(b.value),
        })
    }

    fn advance(&mut self, p: &DualNet, _f: &DualFlows, dt: f64) {
        let sc = p.supercap;
        self.law.advance(p.soc, sc.soc(p.u_c), dt);
    }

    /// Online, the standstill's length is not known: it weighs the stop against
    /// [`crate::start_stop::StartStop::expected_standstill_s`] less the time stood.
    fn engine_mode(
        &mut self,
        p: &DualNet,
        c: &StopChoice<DualFlows>,
    ) -> Result<EngineMode, Infeasible> {
        let e = self.law.costates(p.soc, p.supercap.soc(p.u_c));
        let costates = Costates {
            lambda1: e.lambda1,
            lambda2: e.lambda2,
            lambda_d: self.lambda_d,
        };
        let ahead = c.start_stop.expected_standstill_s - c.standstill.standing_s;
        Ok(pmp_engine_mode(p, &costates, &self.grid, c, ahead))
    }
}

/// Gains of RT2's two loops.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct Rt2Gains {
    /// Battery loop (on s1, state SOC).
    pub battery: PiGains,
    /// Supercapacitor loop (on s2, state SOC_sc).
    pub supercap: PiGains,
    /// The reserve term added to the supercapacitor loop.
    pub reserve: Reserve,
    /// The ceiling term subtracted from the supercapacitor loop.
    pub ceiling: Ceiling,
}

/// RT2's supercapacitor ceiling: above `voltage_v` the loop's s2 falls by
/// `kp·(SOC_sc − SOC_sc(voltage_v))`, so that free braking energy stops filling a
/// supercapacitor that is already above it (`kp` 0: off).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct Ceiling {
    /// Supercapacitor voltage above which the ceiling term acts, V.
    pub voltage_v: f64,
    /// Gain K_c, per unit of SOC_sc (fraction of the usable band).
    pub kp: f64,
}

impl Default for Ceiling {
    /// RT2's tuned ceiling ([`Rt2Gains::default`]): a key left out of
    /// `[strategies.rt2.ceiling]` keeps its tuned value.
    fn default() -> Self {
        Ceiling {
            voltage_v: 15.8,
            kp: 0.0,
        }
    }
}

/// RT2's supercapacitor reserve: below `voltage_v` the loop's s2 rises by
/// `kp·(SOC_sc(voltage_v) − SOC_sc)`, on top of the PI estimate (`kp` 0: off).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct Reserve {
    /// Supercapacitor voltage below which the reserve term acts, V.
    pub voltage_v: f64,
    /// Gain K_r, per unit of SOC_sc (fraction of the usable band).
    pub kp: f64,
}

impl Default for Reserve {
    /// RT2's tuned reserve ([`Rt2Gains::default`]): a key left out of
    /// `[strategies.rt2.reserve]` keeps its tuned value.
    fn default() -> Self {
        Reserve {
            voltage_v: 15.75,
            kp: 0.0,
        }
    }
}

impl Default for Rt2Gains {
    /// Battery loop as RT1's defaults; supercapacitor loop, reserve and ceiling tuned on
    /// WLTC 3b, NEDC, UDDS, HWFET and Artemis Urban, never on the Artemis Rural Road, on the
    /// regulated net, as the best set by corrected fuel (each store at its own price) that
    /// holds |ΔSOC_sc| ≤ 3 % on every training cycle and rides a 10 % stronger eSC
    /// (`cargo run --release -p emsopt-io --example tune_rt2`): a PI loop on U_c,
    /// s2 = 0.8, K_p = 320, K_i = 0.2, with the reserve and ceiling terms off (K = 0; their
    /// voltages are where they would act).
    fn default() -> Self {
        Rt2Gains {
            battery: PiGains {
                s0: 3.8,
                kp: 320.0,
                ki: 0.1,
            },
            supercap: PiGains {
                s0: 0.8,
                kp: 320.0,
                ki: 0.2,
            },
            reserve: Reserve::default(),
            ceiling: Ceiling::default(),
        }
    }
}

impl Rt2 {
    /// RT2 with set points SOC(0) and SOC_sc(U_c(0)), the state at `start` (the first
    /// step, at the initial SOC and supercapacitor voltage).
    pub fn new(gains: Rt2Gains, start: &DualNet, lambda_d: f64, grid: DualSearchGrid) -> Self {
        let sc = start.supercap;
        Rt2 {
            law: Rt2Law {
                battery: LambdaControl::new(gains.battery, start.soc),
                supercap: LambdaControl::new(gains.supercap, sc.soc(start.u_c)),
                reserve: ReserveTerm {
                    soc_sc: sc.soc(gains.reserve.voltage_v),
                    gain: gains.reserve.kp,
                },
                ceiling: CeilingTerm {
                    soc_sc: sc.soc(gains.ceiling.voltage_v),
                    gain: gains.ceiling.kp,
                },
                scale1: start.bat.u_oc * start.limits.capacity_as,
                scale2: start.u_c * sc.capacitance_f,
            },
            lambda_d,
            grid,
        }
    }
}
