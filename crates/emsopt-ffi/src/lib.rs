//! The C ABI of emsopt's causal controllers: RT1 (case study 1, battery only) and RT2 (case
//! study 2, battery and supercapacitor behind a one-way DC/DC). A controller is made from a
//! scenario file (its model: maps, battery, supercapacitor, grids, gains) or from a
//! parameter block on the bundled default model; it is stepped with what the car measures
//! and returns the controls. A step runs on `emsopt_controller` alone, the code `emsopt
//! run`'s RT1 and RT2 run (the measured step and its map cuts by
//! `PowertrainRef::measured_step`, the plant `SingleNet`/`DualNet`, `Rt1`/`Rt2`), so the same
//! measurements give the same controls, bit for bit.
//!
//! Every function returns an [`EmsoptStatus`]; on an error [`emsopt_last_error`] gives the
//! message. Nothing panics across the boundary: a panic is caught and reported as
//! `EMSOPT_STATUS_INTERNAL`. Units are SI.

// The C ABI is unsafe by nature: its functions take raw pointers from C callers. Each
// states its contract under `# Safety` and each block why it holds.
#![allow(
    unsafe_code,
    reason = "the C ABI: every exported function takes raw pointers from its C caller"
)]

use emsopt_controller::case::Case;
use emsopt_controller::case1::{start_stop_step, Rt1, SingleFlows, SingleNet};
use emsopt_controller::case2::{start_stop_step as dual_start_stop_step, DualFlows, DualNet, Rt2};
use emsopt_controller::flows::Infeasible;
use emsopt_controller::kernel::TorqueFactors;
use emsopt_controller::start_stop::{may_stop, EngineMode, Standstill};
use emsopt_controller::step::{Clutch, DriveStep, Measured, StepView};
use emsopt_io::scenario::{Scenario, Setup};
use std::cell::RefCell;
use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

/// What a call gave.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EmsoptStatus {
    /// Success.
    Ok = 0,
    /// A pointer argument was null.
    NullPointer = 1,
    /// An argument or measurement is out of range (the message names it).
    InvalidArgument = 2,
    /// The scenario file cannot be read or is invalid (the message names file and key).
    Scenario = 3,
    /// No control satisfies the limits at this step (the message says which limit).
    Infeasible = 4,
    /// A bug: a panic was caught at the boundary.
    Internal = 5,
}

/// Clutch states, as in the time series' `clutch` column.
pub const EMSOPT_CLUTCH_CLOSED: i32 = 0;
/// The clutch slips (launch).
pub const EMSOPT_CLUTCH_SLIPPING: i32 = 1;
/// The clutch is open (neutral, standstill).
pub const EMSOPT_CLUTCH_OPEN: i32 = 2;

/// What the car measures at one step (SI units).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EmsoptMeasurements {
    /// Step length, s.
    pub dt_s: f64,
    /// Vehicle speed, m/s.
    pub vehicle_speed_mps: f64,
    /// Engaged gear, 0 = neutral.
    pub gear: i32,
    /// `EMSOPT_CLUTCH_CLOSED`, `_SLIPPING` or `_OPEN`.
    pub clutch: i32,
    /// Engine speed, rad/s (0 with the engine stopped at a standstill: the step is then
    /// evaluated at the idle speed).
    pub engine_speed_radps: f64,
    /// Torque the primary shaft needs, N·m.
    pub primary_shaft_torque_nm: f64,
    /// Auxiliary load, current part, A. A load draws `current + power/U_bus`: give a
    /// constant-current load here (and 0 W in `aux_power_w`), a constant-power load in
    /// `aux_power_w` (and 0 A here).
    pub aux_current_a: f64,
    /// Electric supercharger load, current part, A (at the supercapacitor's terminals in
    /// case study 2).
    pub esc_current_a: f64,
    /// Battery state of charge, fraction (0..1).
    pub battery_soc: f64,
    /// Supercapacitor voltage, V (case study 2; ignored in case 1).
    pub supercap_voltage_v: f64,
    /// Auxiliary load, power part drawn at the bus voltage, W.
    pub aux_power_w: f64,
    /// Electric supercharger load, power part drawn at its bus voltage, W.
    pub esc_power_w: f64,
    /// Start-stop: the time the car has stood at the step's start, s (read while
    /// `standstill` is 1).
    pub standing_s: f64,
    /// Start-stop: 1 while the car stands with the clutch open, else 0.
    pub standstill: i32,
    /// Start-stop: 1 when the driver asks to move off at the step's end (the restart), else 0.
    pub launch: i32,
    /// Start-stop: 1 when the engine is stopped at the step's start, else 0.
    pub engine_stopped: i32,
}

/// The engine runs over the step.
pub const EMSOPT_ENGINE_RUNNING: i32 = 0;
/// Start-stop keeps the engine stopped over the step.
pub const EMSOPT_ENGINE_OFF: i32 = 1;
/// Start-stop restarts the engine within the step (stopped, then cranked).
pub const EMSOPT_ENGINE_CRANK: i32 = 2;

/// The C ABI's code of an engine mode.
fn engine_mode(mode: EngineMode) -> i32 {
    match mode {
        EngineMode::Running => EMSOPT_ENGINE_RUNNING,
        EngineMode::Off => EMSOPT_ENGINE_OFF,
        EngineMode::Crank => EMSOPT_ENGINE_CRANK,
    }
}

/// What the controller decides for the step.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EmsoptControls {
    /// Alternator current set point, A.
    pub alternator_current_a: f64,
    /// Alternator torque on its shaft at that current, N·m.
    pub alternator_torque_nm: f64,
    /// DC/DC output current into the supercapacitor, A (0 in case study 1).
    pub dcdc_current_a: f64,
    /// The battery loop's equivalence factor s1 used, –.
    pub s1: f64,
    /// The supercapacitor loop's equivalence factor s2 used, – (0 in case study 1).
    pub s2: f64,
    /// The voltage set point that realises the alternator current on the present battery
    /// state (the step's mean bus voltage at that current), V: what an intelligent
    /// alternator takes over LIN.
    pub alternator_setpoint_v: f64,
    /// Start-stop's decision for the step: `EMSOPT_ENGINE_RUNNING`, `_OFF` or `_CRANK`
    /// (always running without `[start_stop]`).
    pub engine_mode: i32,
}

/// The λ-control gains and set points, on the bundled default model.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EmsoptParams {
    /// 1 (RT1) or 2 (RT2).
    pub case_study: i32,
    /// Battery loop: initial equivalence factor s0, –.
    pub battery_s0: f64,
    /// Battery loop: proportional gain, per unit SOC.
    pub battery_kp: f64,
    /// Battery loop: integral gain, per unit SOC and second.
    pub battery_ki: f64,
    /// Supercapacitor loop (RT2): s0, –.
    pub supercap_s0: f64,
    /// Supercapacitor loop (RT2): proportional gain, per unit SOC_sc.
    pub supercap_kp: f64,
    /// Supercapacitor loop (RT2): integral gain, per unit SOC_sc and second.
    pub supercap_ki: f64,
    /// Battery SOC set point, fraction.
    pub soc_set_point: f64,
    /// Supercapacitor voltage set point, V (RT2).
    pub supercap_set_point_v: f64,
}

enum Law {
    Single(Rt1),
    Dual(Rt2),
}

/// The state an RT1 or RT2 controller carries between steps
/// ([`EmsoptController::dynamic_state`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DynamicState {
    /// The λ-control loops' integrals: the battery's SOC loop, then (RT2) the
    /// supercapacitor's; `[s, 0]` for RT1.
    pub integrals: [f64; 2],
    /// The last step's alternator current, A (none before the first step).
    pub i_alt_prev: Option<f64>,
    /// The battery's polarisation, V per RC branch.
    pub u_p: emsopt_core::battery::PolarisationState,
    /// Whether start-stop restarted the engine in the present standstill (it then stays
    /// on until the car has moved).
    pub cranked: bool,
}

/// An RT1 or RT2 controller with its model (opaque to C).
// The model (`setup`) owns the tables; each step runs on `emsopt_controller` alone: the
// measured step and its map cuts, the plant at that step, the search and the λ-control law.
pub struct EmsoptController {
    setup: Setup,
    now: DriveStep,
    fuel_cut: Vec<f64>,
    eta_cut: Vec<f64>,
    law: Law,
    initial: (f64, f64),
    /// The last step's alternator current, A, for the rate limit (none before the first).
    i_alt_prev: Option<f64>,
    /// The battery's polarisation after the last step, V per branch (0 before the first;
    /// always 0 without polarisation).
    u_p: emsopt_core::battery::PolarisationState,
    /// Whether start-stop restarted the engine in the present standstill.
    cranked: bool,
}

thread_local! {
    static LAST_ERROR: RefCell<String> = const { RefCell::new(String::new()) };
}

fn fail(status: EmsoptStatus, message: String) -> EmsoptStatus {
    LAST_ERROR.with(|e| *e.borrow_mut() = message);
    status
}

/// Runs `f`, turning a panic into `Internal`.
fn guard(f: impl FnOnce() -> EmsoptStatus) -> EmsoptStatus {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(s) => s,
        Err(p) => {
            let what = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            fail(
                EmsoptStatus::Internal,
                format!("internal error (please report): {what}"),
            )
        }
    }
}

impl EmsoptController {
    fn new(setup: Setup, case: Case, initial: (f64, f64)) -> Self {
        let pt = &setup.powertrain;
        let now = DriveStep::default();
        let fuel_cut = vec![0.0; pt.engine.fuel.y_axis().len()];
        let eta_cut = vec![0.0; pt.alternator.efficiency.y_axis().len()];
        let law = Self::law(
            &setup,
            setup.powertrain.as_ref().view(&now, &fuel_cut, &eta_cut),
            case,
            initial,
        );
        EmsoptController {
            now,
            fuel_cut,
            eta_cut,
            setup,
            law,
            initial,
            i_alt_prev: None,
            u_p: [0.0; emsopt_core::battery::BRANCHES],
            cranked: false,
        }
    }

    /// The law of `case` from the `initial` state.
    fn law(setup: &Setup, view: StepView, case: Case, (soc0, u_c0): (f64, f64)) -> Law {
        let sc = setup;
        match case {
            Case::Single => Law::Single(setup.rt1(soc0)),
            Case::Dual => {
                // RT2's set points are the initial state (the step does not matter).
                let start = DualNet::new(
                    0,
                    view,
                    soc0,
                    u_c0,
                    setup.battery.at(soc0),
                    setup.battery.limits(),
                    &sc.supercap,
                    &sc.dcdc,
                );
                Law::Dual(setup.rt2(&start))
            }
        }
    }

    /// Whether the scenario turns the eSC off (`loads.esc.source = "off"`): its load is then
    /// 0 and a front end need not ask for it.
    pub fn esc_off(&self) -> bool {
        self.setup.scenario.loads.esc.source == "off"
    }

    /// One control step (the Rust side of [`emsopt_controller_step`]).
    pub fn step(
        &mut self,
        m: &EmsoptMeasurements,
    ) -> Result<EmsoptControls, (EmsoptStatus, String)> {
        let invalid = |e: String| (EmsoptStatus::InvalidArgument, e);
        let clutch = match m.clutch {
            EMSOPT_CLUTCH_CLOSED => Clutch::Closed,
            EMSOPT_CLUTCH_SLIPPING => Clutch::Slipping,
            EMSOPT_CLUTCH_OPEN => Clutch::Open,
            c => {
                return Err(invalid(format!(
                    "clutch = {c}: must be 0 (closed), 1 (slipping) or 2 (open)"
                )))
            }
        };
        let gear = u8::try_from(m.gear).map_err(|_| {
            invalid(format!(
                "gear = {}: must be 0 (neutral) or a gear number",
                m.gear
            ))
        })?;
        for (name, v) in [
            ("standstill", m.standstill),
            ("launch", m.launch),
            ("engine_stopped", m.engine_stopped),
        ] {
            if v != 0 && v != 1 {
                return Err(invalid(format!("{name} = {v}: must be 0 or 1")));
            }
        }
        if m.standstill == 1 && !(m.standing_s.is_finite() && m.standing_s >= 0.0) {
            return Err(invalid(format!(
                "standing_s = {}: must be a time ≥ 0 s while standstill = 1",
                m.standing_s
            )));
        }
        if m.engine_stopped == 1 && m.standstill == 0 {
            return Err(invalid(
                "engine_stopped = 1 while standstill = 0: start-stop restarts the engine before the car moves (a crank at the standstill's last step)".into(),
            ));
        }
        if !(m.battery_soc.is_finite() && (0.0..=1.0).contains(&m.battery_soc)) {
            return Err(invalid(format!(
                "battery_soc = {}: must be a fraction in 0..1 (not %)",
                m.battery_soc
            )));
        }
        let meas = Measured {
            dt_s: m.dt_s,
            speed_mps: m.vehicle_speed_mps,
            gear,
            clutch,
            // A stopped engine stands still; the step is evaluated where it would idle,
            // as a cycle's standstill is.
            omega_ice: if m.standstill == 1 && m.engine_speed_radps == 0.0 {
                self.setup.powertrain.engine.idle_speed
            } else {
                m.engine_speed_radps
            },
            t_ps: m.primary_shaft_torque_nm,
            i_aux: m.aux_current_a,
            p_aux_w: m.aux_power_w,
            i_esc: m.esc_current_a,
            p_esc_w: m.esc_power_w,
        };
        let pt = self.setup.powertrain.as_ref();
        self.now = pt.measured_step(&meas).map_err(|b| {
            invalid(
                emsopt_core::Error::Parameter {
                    name: format!("measurement {}", b.name),
                    value: b.value,
                    problem: match b.limit {
                        Some(l) => format!("{} (limit {l})", b.problem),
                        None => b.problem.into(),
                    },
                }
                .to_string(),
            )
        })?;
        pt.cut_maps(&self.now, &mut self.fuel_cut, &mut self.eta_cut);
        let infeasible = |e: Infeasible| {
            (
                EmsoptStatus::Infeasible,
                format!("no admissible control: {e}"),
            )
        };
        let sc = &self.setup;
        let soc = m.battery_soc;
        // The polarisation is the controller's own estimate, integrated from the currents
        // it decided (an open-loop observer: in a replay, the very values of the run).
        let bat = self.setup.battery.at_step(
            soc,
            self.u_p,
            m.dt_s,
            self.setup.powertrain.alternator.regulator_min_v,
            self.setup.powertrain.alternator.regulator_max_v,
        );
        let limits = self.setup.battery.limits();
        let view = pt.view(&self.now, &self.fuel_cut, &self.eta_cut);
        let standstill = (m.standstill != 0).then_some(Standstill {
            standing_s: m.standing_s,
            launch: m.launch != 0,
            remaining_s: None,
        });
        let battery = &self.setup.battery;
        let reg = (
            self.setup.powertrain.alternator.regulator_min_v,
            self.setup.powertrain.alternator.regulator_max_v,
        );
        match &mut self.law {
            Law::Single(rt) => {
                // `emsopt run` searches with cached torque factors; here each step is
                // searched once, so they are computed as the search goes: the same bits.
                let factors =
                    TorqueFactors::computed(self.setup.scenario.strategies.grid.points.max(2));
                let p = SingleNet::new(0, view, soc, bat, limits).with_factors(factors);
                let p = self.i_alt_prev.map_or(p, |i| p.after(i));
                if standstill.is_none() {
                    self.cranked = false;
                }
                let (d, f, mode) =
                    match may_stop(self.setup.drive.start_stop, standstill, self.cranked) {
                        Some((ss, st)) => {
                            // A crank at the next step, from the state this step leaves, on
                            // this step's loads: what the simulations check.
                            let next = |f: &SingleFlows| {
                                let bat =
                                    battery.at_step(f.soc_next, f.u_p_next, m.dt_s, reg.0, reg.1);
                                SingleNet::new(0, view, f.soc_next, bat, limits)
                            };
                            start_stop_step(rt, &p, &ss, st, m.engine_stopped != 0, next)
                                .map_err(infeasible)?
                        }
                        None => {
                            let (d, f) = emsopt_core::cpu::single_closed_loop_step(rt, &p)
                                .map_err(infeasible)?;
                            (d, f, EngineMode::Running)
                        }
                    };
                self.cranked |= mode == EngineMode::Crank;
                self.i_alt_prev = Some(f.i_alt);
                self.u_p = f.u_p_next;
                Ok(EmsoptControls {
                    alternator_current_a: d.i_alt,
                    alternator_torque_nm: f.t_alt,
                    dcdc_current_a: 0.0,
                    s1: d.s1.unwrap_or(f64::NAN),
                    s2: 0.0,
                    alternator_setpoint_v: f.u_bat,
                    engine_mode: engine_mode(mode),
                })
            }
            Law::Dual(rt) => {
                let u_c = m.supercap_voltage_v;
                if !u_c.is_finite() || u_c <= 0.0 {
                    return Err(invalid(format!(
                        "supercap_voltage_v = {u_c}: must be a positive voltage"
                    )));
                }
                let (lo, hi) = (sc.supercap.hard_min_v, sc.supercap.hard_max_v);
                if !(lo..=hi).contains(&u_c) {
                    return Err(invalid(format!(
                        "supercap_voltage_v = {u_c}: outside the supercapacitor's hard limits [{lo}, {hi}] V, a state no control makes admissible (the one-way DC/DC can only charge it, only the eSC discharges it); check the measurement or supercap.hard_min_v/hard_max_v"
                    )));
                }
                let p = DualNet::new(0, view, soc, u_c, bat, limits, &sc.supercap, &sc.dcdc);
                let p = self.i_alt_prev.map_or(p, |i| p.after(i));
                if standstill.is_none() {
                    self.cranked = false;
                }
                let (d, f, mode) =
                    match may_stop(self.setup.drive.start_stop, standstill, self.cranked) {
                        Some((ss, st)) => {
                            let next = |f: &DualFlows| {
                                let bat =
                                    battery.at_step(f.soc_next, f.u_p_next, m.dt_s, reg.0, reg.1);
                                DualNet::new(
                                    0,
                                    view,
                                    f.soc_next,
                                    f.u_c_next,
                                    bat,
                                    limits,
                                    &sc.supercap,
                                    &sc.dcdc,
                                )
                            };
                            dual_start_stop_step(rt, &p, &ss, st, m.engine_stopped != 0, next)
                                .map_err(infeasible)?
                        }
                        None => {
                            let (d, f) = emsopt_core::cpu::dual_closed_loop_step(rt, &p)
                                .map_err(infeasible)?;
                            (d, f, EngineMode::Running)
                        }
                    };
                self.cranked |= mode == EngineMode::Crank;
                self.i_alt_prev = Some(f.i_alt);
                self.u_p = f.u_p_next;
                Ok(EmsoptControls {
                    alternator_current_a: d.i_alt,
                    alternator_torque_nm: f.bus().t_alt,
                    dcdc_current_a: d.i_dc,
                    s1: d.s1.unwrap_or(f64::NAN),
                    s2: d.s2.unwrap_or(f64::NAN),
                    alternator_setpoint_v: f.bus().u_bat,
                    engine_mode: engine_mode(mode),
                })
            }
        }
    }

    /// What the controller carries from one step to the next: its λ-control loops'
    /// integrals, the last alternator current (the rate limit) and the polarisation it
    /// integrates. With the scenario and case it was built from, this is all of it
    /// ([`EmsoptController::restore`]).
    pub fn dynamic_state(&self) -> DynamicState {
        let integrals = match &self.law {
            Law::Single(rt) => [rt.law.control.integral(), 0.0],
            Law::Dual(rt) => [rt.law.battery.integral(), rt.law.supercap.integral()],
        };
        DynamicState {
            integrals,
            i_alt_prev: self.i_alt_prev,
            u_p: self.u_p,
            cranked: self.cranked,
        }
    }

    /// Sets the state [`EmsoptController::dynamic_state`] gave, on a controller built from
    /// the same scenario and case: the next step is then the one the first would have made.
    /// A state that is not finite is refused.
    pub fn restore(&mut self, state: &DynamicState) -> Result<(), String> {
        let finite = state
            .integrals
            .iter()
            .chain(&state.u_p)
            .all(|x| x.is_finite())
            && state.i_alt_prev.is_none_or(f64::is_finite);
        if !finite {
            return Err(format!(
                "controller state {state:?}: every value must be finite"
            ));
        }
        match &mut self.law {
            Law::Single(rt) => {
                if state.integrals[1] != 0.0 {
                    return Err(format!(
                        "controller state {state:?}: an RT1 controller has one loop; the second integral must be 0"
                    ));
                }
                rt.law.control = rt.law.control.with_integral(state.integrals[0]);
            }
            Law::Dual(rt) => {
                rt.law.battery = rt.law.battery.with_integral(state.integrals[0]);
                rt.law.supercap = rt.law.supercap.with_integral(state.integrals[1]);
            }
        }
        self.i_alt_prev = state.i_alt_prev;
        self.u_p = state.u_p;
        self.cranked = state.cranked;
        Ok(())
    }

    /// Back to the state after construction.
    pub fn reset(&mut self) {
        let case = match self.law {
            Law::Single(_) => Case::Single,
            Law::Dual(_) => Case::Dual,
        };
        let view = self
            .setup
            .powertrain
            .as_ref()
            .view(&self.now, &self.fuel_cut, &self.eta_cut);
        self.law = Self::law(&self.setup, view, case, self.initial);
        self.i_alt_prev = None;
        self.u_p = [0.0; emsopt_core::battery::BRANCHES];
        self.cranked = false;
    }
}

/// The case study a C caller numbers `case_study`.
fn case_of(case_study: i32) -> Result<Case, (EmsoptStatus, String)> {
    Case::from_number(case_study.into()).ok_or_else(|| {
        (
            EmsoptStatus::InvalidArgument,
            format!("case_study = {case_study}: must be 1 (RT1, battery only) or 2 (RT2, with supercapacitor)"),
        )
    })
}

/// A controller from a scenario (the Rust side of the constructors): RT1 or RT2 by `case`;
/// `initial`: set points (SOC fraction, U_c V), else the scenario's
/// ([`Scenario::controller_settings`]); `base`: the folder the scenario's paths are relative
/// to.
pub fn build(
    scenario: Scenario,
    label: &str,
    base: &Path,
    case: Case,
    initial: Option<(f64, f64)>,
) -> Result<Box<EmsoptController>, (EmsoptStatus, String)> {
    let setup = scenario
        .build(label, base)
        .map_err(|e| (EmsoptStatus::Scenario, e.to_string()))?;
    if setup.powertrain.engine.emission_weights.any() {
        return Err((
            EmsoptStatus::Scenario,
            format!("{label}: engine.emission_weights: the controller on its own (C ABI, FMU, Python Controller) minimises fuel only; set the weights to 0 for it (emsopt run prices pollutants)"),
        ));
    }
    let initial = initial.unwrap_or_else(|| {
        let c = setup.scenario.controller_settings(case);
        (c.soc, c.u_c_v)
    });
    Ok(Box::new(EmsoptController::new(setup, case, initial)))
}

/// Makes an RT1 (`case_study` 1) or RT2 (2) controller from a scenario TOML file (`path`
/// NULL: the bundled default scenario): its model, grids, gains and, as set points, its
/// initial SOC and supercapacitor voltage. On success `*out` owns the controller; free it
/// with [`emsopt_controller_free`].
///
/// # Safety
/// `path` is NULL or a NUL-terminated string; `out` points to writable storage.
#[no_mangle]
pub unsafe extern "C" fn emsopt_controller_from_scenario(
    path: *const c_char,
    case_study: i32,
    out: *mut *mut EmsoptController,
) -> EmsoptStatus {
    guard(|| {
        if out.is_null() {
            return fail(EmsoptStatus::NullPointer, "out is NULL".into());
        }
        let case = match case_of(case_study) {
            Ok(c) => c,
            Err((s, m)) => return fail(s, m),
        };
        let made = if path.is_null() {
            build(
                Scenario::default(),
                "bundled default scenario",
                Path::new("."),
                case,
                None,
            )
        } else {
            // SAFETY: the caller passes a NUL-terminated string.
            let p = match unsafe { CStr::from_ptr(path) }.to_str() {
                Ok(p) => p.to_string(),
                Err(_) => return fail(EmsoptStatus::InvalidArgument, "path is not UTF-8".into()),
            };
            let p = Path::new(&p);
            match Scenario::read(p) {
                Ok(s) => build(
                    s,
                    &p.display().to_string(),
                    p.parent().unwrap_or(Path::new(".")),
                    case,
                    None,
                ),
                Err(e) => Err((EmsoptStatus::Scenario, e.to_string())),
            }
        };
        match made {
            Ok(c) => {
                // SAFETY: `out` is non-null and writable (checked above, promised by the caller).
                unsafe { *out = Box::into_raw(c) };
                EmsoptStatus::Ok
            }
            Err((s, m)) => fail(s, m),
        }
    })
}

/// Makes a controller on the bundled default model with the gains and set points of
/// `params`.
///
/// # Safety
/// `params` points to an `EmsoptParams`; `out` points to writable storage.
#[no_mangle]
pub unsafe extern "C" fn emsopt_controller_from_params(
    params: *const EmsoptParams,
    out: *mut *mut EmsoptController,
) -> EmsoptStatus {
    guard(|| {
        if params.is_null() || out.is_null() {
            return fail(EmsoptStatus::NullPointer, "params or out is NULL".into());
        }
        // SAFETY: non-null, and the caller promises an EmsoptParams.
        let p = unsafe { *params };
        let case = match case_of(p.case_study) {
            Ok(c) => c,
            Err((s, m)) => return fail(s, m),
        };
        let two = case.has_supercap();
        let mut s = Scenario::default();
        s.strategies.rt1 = emsopt_core::lambda_control::PiGains {
            s0: p.battery_s0,
            kp: p.battery_kp,
            ki: p.battery_ki,
        };
        s.strategies.rt2.battery = s.strategies.rt1;
        // Case 1 has no supercapacitor loop: its fields are not read (and may be left 0).
        if two {
            s.strategies.rt2.supercap = emsopt_core::lambda_control::PiGains {
                s0: p.supercap_s0,
                kp: p.supercap_kp,
                ki: p.supercap_ki,
            };
        }
        let supercap_fields = [
            ("supercap_s0", p.supercap_s0, true),
            ("supercap_kp", p.supercap_kp, false),
            ("supercap_ki", p.supercap_ki, false),
        ];
        for (name, v, is_s0) in [
            ("battery_s0", p.battery_s0, true),
            ("battery_kp", p.battery_kp, false),
            ("battery_ki", p.battery_ki, false),
        ]
        .into_iter()
        .chain(supercap_fields.into_iter().filter(|_| two))
        {
            // s0 > 0: electricity has a positive fuel price; a negative K_p or K_i drives
            // the state away from its set point.
            let ok = v.is_finite() && if is_s0 { v > 0.0 } else { v >= 0.0 };
            if !ok {
                return fail(
                    EmsoptStatus::InvalidArgument,
                    format!(
                        "{name} = {v}: must be finite and {}",
                        if is_s0 { "> 0" } else { "≥ 0" }
                    ),
                );
            }
        }
        if !(p.soc_set_point > 0.0 && p.soc_set_point < 1.0) {
            return fail(
                EmsoptStatus::InvalidArgument,
                format!(
                    "soc_set_point = {}: must be a fraction in (0, 1)",
                    p.soc_set_point
                ),
            );
        }
        let sc = &s.supercap;
        if two
            && !(p.supercap_set_point_v > sc.hard_min_v && p.supercap_set_point_v < sc.hard_max_v)
        {
            return fail(
                EmsoptStatus::InvalidArgument,
                format!(
                    "supercap_set_point_v = {}: must lie between the supercapacitor's limits {} and {} V",
                    p.supercap_set_point_v, sc.hard_min_v, sc.hard_max_v
                ),
            );
        }
        match build(
            s,
            "parameter block",
            Path::new("."),
            case,
            Some((p.soc_set_point, p.supercap_set_point_v)),
        ) {
            Ok(c) => {
                // SAFETY: `out` is non-null and writable.
                unsafe { *out = Box::into_raw(c) };
                EmsoptStatus::Ok
            }
            Err((s, m)) => fail(s, m),
        }
    })
}

/// One control step: decides the controls for the measured step, then advances the
/// λ-control loops over `dt_s`. Allocates nothing.
///
/// # Safety
/// `ctl` comes from a constructor and is not freed; `m` and `out` are valid pointers.
#[no_mangle]
pub unsafe extern "C" fn emsopt_controller_step(
    ctl: *mut EmsoptController,
    m: *const EmsoptMeasurements,
    out: *mut EmsoptControls,
) -> EmsoptStatus {
    guard(|| {
        if ctl.is_null() || m.is_null() || out.is_null() {
            return fail(
                EmsoptStatus::NullPointer,
                "ctl, measurements or controls is NULL".into(),
            );
        }
        // SAFETY: non-null; the caller promises live, exclusive objects.
        let (c, m) = unsafe { (&mut *ctl, &*m) };
        match c.step(m) {
            Ok(u) => {
                // SAFETY: `out` is non-null and writable.
                unsafe { *out = u };
                EmsoptStatus::Ok
            }
            Err((s, msg)) => fail(s, msg),
        }
    })
}

/// Back to the state just after construction (the loops' integrals cleared).
///
/// # Safety
/// `ctl` comes from a constructor and is not freed.
#[no_mangle]
pub unsafe extern "C" fn emsopt_controller_reset(ctl: *mut EmsoptController) -> EmsoptStatus {
    guard(|| {
        if ctl.is_null() {
            return fail(EmsoptStatus::NullPointer, "ctl is NULL".into());
        }
        // SAFETY: non-null; the caller promises a live controller.
        unsafe { &mut *ctl }.reset();
        EmsoptStatus::Ok
    })
}

/// Frees a controller (NULL is ignored).
///
/// # Safety
/// `ctl` is NULL or comes from a constructor and is not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn emsopt_controller_free(ctl: *mut EmsoptController) {
    if !ctl.is_null() {
        // SAFETY: made by Box::into_raw in a constructor, freed once.
        let _ = catch_unwind(AssertUnwindSafe(|| drop(unsafe { Box::from_raw(ctl) })));
    }
}

/// Copies the message of the calling thread's last error, NUL-terminated and cut to fit,
/// into `buf` of `len` bytes; returns the message's full length in bytes (without the NUL).
/// With `buf` NULL or `len` 0 it only returns the length.
///
/// # Safety
/// `buf` is NULL or points to `len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn emsopt_last_error(buf: *mut c_char, len: usize) -> usize {
    LAST_ERROR.with(|e| {
        let e = e.borrow();
        let bytes = e.as_bytes();
        if !buf.is_null() && len > 0 {
            let n = bytes.len().min(len - 1);
            // SAFETY: `buf` has `len` bytes, we write n + 1 ≤ len.
            unsafe {
                std::ptr::copy_nonoverlapping(bytes.as_ptr(), buf.cast::<u8>(), n);
                *buf.add(n) = 0;
            }
        }
        bytes.len()
    })
}

/// Bytes of the controller's own state: the λ-control loops and set points (what an ECU
/// keeps between steps); the model it evaluates is separate, read-only data.
#[no_mangle]
pub extern "C" fn emsopt_controller_state_size(case_study: i32) -> usize {
    match Case::from_number(case_study.into()) {
        Some(Case::Dual) => std::mem::size_of::<Rt2>(),
        _ => std::mem::size_of::<Rt1>(),
    }
}
