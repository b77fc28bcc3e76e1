//! What both electric structures share at one step: the flows on the drivetrain, the
//! alternator and the battery bus ([`BusFlows`]), the limits an operating point can break
//! ([`Infeasible`]), and the checks of the limits both apply.

use crate::battery::{BatteryAt, BatteryLimits};
use core::fmt;

/// A limit an operating point breaks. `Copy`, so the hot path never allocates for it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Infeasible {
    /// Alternator current outside `[0, I_alt,max]`, A.
    AlternatorCurrent { i_a: f64, max_a: f64 },
    /// Alternator current rising from the previous step's faster than its rate limit
    /// allows, A.
    AlternatorRate {
        i_a: f64,
        prev_a: f64,
        max_step_a: f64,
    },
    /// Engine torque above full load, N·m.
    EngineTorque { t_nm: f64, max_nm: f64 },
    /// Battery current outside its limits, A.
    BatteryCurrent { i_a: f64, min_a: f64, max_a: f64 },
    /// A charge current beyond what the battery accepts at its SOC, A (charge < 0).
    ChargeAcceptance { i_a: f64, limit_a: f64, soc: f64 },
    /// SOC after the step outside its limits, fraction.
    Soc { soc: f64, min: f64, max: f64 },
    /// Supercapacitor voltage outside its limits, V.
    SupercapVoltage { u_v: f64, min_v: f64, max_v: f64 },
    /// Supercapacitor voltage below the battery's highest voltage of the step plus the
    /// margin, V: the one-way DC/DC from the battery bus cannot hold it there.
    SupercapBelowBattery {
        u_v: f64,
        floor_v: f64,
        margin_v: f64,
    },
    /// A power beyond what a storage can deliver, `P > U²/(4R)`, W.
    StoragePower { p_w: f64, max_w: f64 },
    /// DC/DC output current outside its limits, A.
    DcdcCurrent { i_a: f64, max_a: f64 },
    /// An alternator current that leaves the bus (the step's mean voltage) below the
    /// regulator's lowest voltage while the alternator delivers and is not saturated at its
    /// maximum, V.
    RegulatorWindow { i_a: f64, u_v: f64, min_v: f64 },
    /// A restart whose cranking leaves the bus below the lowest voltage allowed, V.
    CrankingVoltage { u_v: f64, min_v: f64 },
}

impl fmt::Display for Infeasible {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Infeasible::AlternatorCurrent { i_a, max_a } => {
                write!(f, "alternator current {i_a:.2} A outside [0, {max_a:.2}] A")
            }
            Infeasible::AlternatorRate {
                i_a,
                prev_a,
                max_step_a,
            } => write!(
                f,
                "alternator current {i_a:.2} A more than {max_step_a:.2} A above the previous step's {prev_a:.2} A (its rate limit)"
            ),
            Infeasible::EngineTorque { t_nm, max_nm } => {
                write!(
                    f,
                    "engine torque {t_nm:.2} N·m above full load {max_nm:.2} N·m"
                )
            }
            Infeasible::BatteryCurrent { i_a, min_a, max_a } => {
                write!(f, "battery current {i_a:.2} A outside [{min_a}, {max_a}] A")
            }
            Infeasible::ChargeAcceptance { i_a, limit_a, soc } => write!(
                f,
                "battery charge current {:.2} A beyond its charge acceptance {limit_a:.2} A at SOC {:.1} %",
                -i_a,
                soc * 100.0
            ),
            Infeasible::Soc { soc, min, max } => write!(
                f,
                "battery SOC would reach {:.3} %, outside [{:.1}, {:.1}] %",
                soc * 100.0,
                min * 100.0,
                max * 100.0
            ),
            Infeasible::SupercapVoltage { u_v, min_v, max_v } => {
                write!(
                    f,
                    "supercapacitor voltage {u_v:.3} V outside [{min_v}, {max_v}] V"
                )
            }
            Infeasible::SupercapBelowBattery {
                u_v,
                floor_v,
                margin_v,
            } => write!(
                f,
                "supercapacitor voltage {u_v:.3} V below {floor_v:.3} V, the battery's highest voltage this step plus the {margin_v} V margin (a one-way DC/DC from the battery bus cannot hold the supercapacitor below the battery)"
            ),
            Infeasible::StoragePower { p_w, max_w } => {
                write!(
                    f,
                    "storage power {p_w:.0} W beyond its limit U²/(4R) = {max_w:.0} W"
                )
            }
            Infeasible::RegulatorWindow { i_a, u_v, min_v } => write!(
                f,
                "alternator current {i_a:.2} A leaves the bus at {u_v:.3} V, below the regulator's lowest {min_v} V (deliver nothing, enough to hold it, or the alternator's maximum)"
            ),
            Infeasible::DcdcCurrent { i_a, max_a } => {
                write!(f, "DC/DC output current {i_a:.2} A outside [0, {max_a}] A")
            }
            Infeasible::CrankingVoltage { u_v, min_v } => write!(
                f,
                "cranking would leave the bus at {u_v:.2} V, below start_stop.min_cranking_voltage_v = {min_v} V"
            ),
        }
    }
}

/// Checks that alternator current `i_alt` rises from the previous step's `prev` by no more
/// than the step's rate limit allows.
#[inline(always)]
pub(crate) fn check_alternator_rise(
    s: &crate::step::DriveStep,
    prev: Option<f64>,
    i_alt: f64,
) -> Result<(), Infeasible> {
    match prev {
        Some(prev) if i_alt - prev > s.alt_step_a + 1e-9 => Err(Infeasible::AlternatorRate {
            i_a: i_alt,
            prev_a: prev,
            max_step_a: s.alt_step_a,
        }),
        _ => Ok(()),
    }
}

/// Checks that alternator current `i_alt` keeps the bus at `u_bus` (V, the step's mean)
/// inside the regulator's window from below: at or above the battery's `bus_min_v`
/// whenever the alternator delivers (`i_alt > 0`) and is not at a limit (`at_limit`: its
/// maximum current, its rate limit's ceiling or the engine's full load), where the
/// regulator saturates and the bus may sag. The admissible alternator currents of a step
/// are then `{0} ∪ [I_min, I_hi] ∪ {I_hi}`.
#[inline(always)]
pub(crate) fn check_regulator_window(
    bat: &BatteryAt,
    i_alt: f64,
    u_bus: f64,
    at_limit: bool,
) -> Result<(), Infeasible> {
    if below_regulator_window(bat, i_alt, u_bus, at_limit) {
        return Err(Infeasible::RegulatorWindow {
            i_a: i_alt,
            u_v: u_bus,
            min_v: bat.bus_min_v,
        });
    }
    Ok(())
}

/// [`check_regulator_window`]'s test alone, straight-line: what the search kernels mask.
#[inline(always)]
pub(crate) fn below_regulator_window(
    bat: &BatteryAt,
    i_alt: f64,
    u_bus: f64,
    at_limit: bool,
) -> bool {
    (i_alt > 0.0) & !at_limit & (u_bus < bat.bus_min_v - 1e-9)
}

/// Whether an alternator current `i_alt` (A) with engine torque `t_ice` (N·m) is at a limit
/// of the step (`i_sat`, A: the alternator's maximum or its rate ceiling, whichever is lower;
/// `t_max`, N·m: the engine's full load), where the regulator saturates.
#[inline(always)]
pub(crate) fn at_alternator_limit(i_alt: f64, i_sat: f64, t_ice: f64, t_max: f64) -> bool {
    let tol = 1e-9;
    (i_alt >= i_sat - tol) | (t_ice >= t_max * (1.0 - tol) - tol)
}

/// Checks a battery current against the static limits and the charge acceptance at
/// SOC `soc` (figures `bat`).
#[inline(always)]
pub(crate) fn check_battery_current(
    b: &BatteryLimits,
    bat: &BatteryAt,
    soc: f64,
    i_bat: f64,
) -> Result<(), Infeasible> {
    let tol = 1e-9;
    if i_bat < b.current_min_a - tol || i_bat > b.current_max_a + tol {
        return Err(Infeasible::BatteryCurrent {
            i_a: i_bat,
            min_a: b.current_min_a,
            max_a: b.current_max_a,
        });
    }
    if i_bat < -bat.charge_limit_a - tol {
        return Err(Infeasible::ChargeAcceptance {
            i_a: i_bat,
            limit_a: bat.charge_limit_a,
            soc,
        });
    }
    Ok(())
}

/// The flows both electric structures share: drivetrain, alternator and battery bus.
/// Built by [`crate::case1::SingleFlows::bus`] and [`crate::case2::DualFlows::bus`] for the books and the outputs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BusFlows {
    /// Alternator current, A.
    pub i_alt: f64,
    /// Battery current (discharge > 0), A.
    pub i_bat: f64,
    /// The current that moves the stored charge (`I_bat` discharging, `η_coul·I_bat`
    /// charging), A: `dSOC/dt = −i_stored/Q_bat`.
    pub i_stored: f64,
    /// The battery's charge acceptance at the step's SOC, A (≥ 0).
    pub charge_limit_a: f64,
    /// Battery open-circuit voltage, V.
    pub u_oc: f64,
    /// Bus voltage (the step's mean), V.
    pub u_bat: f64,
    /// Alternator efficiency.
    pub eta_alt: f64,
    /// Alternator electrical power, W.
    pub p_alt_e: f64,
    /// Alternator mechanical power, W.
    pub p_alt_m: f64,
    /// Alternator torque, N·m.
    pub t_alt: f64,
    /// Engine torque, N·m.
    pub t_ice: f64,
    /// Fuel rate, kg/s.
    pub fuel_rate: f64,
    /// Cost rate, kg/s: the fuel rate plus the priced pollutants' (paper Remark 1); the
    /// fuel rate when none is priced.
    pub cost_rate: f64,
    /// HC, CO and NOx rates, kg/s (zeros when the engine has no pollutant maps).
    pub emissions: [f64; 3],
    /// Brake power, W.
    pub p_brake: f64,
    /// Gearbox loss, W.
    pub p_gb_loss: f64,
    /// Clutch loss, W.
    pub p_clutch_loss: f64,
    /// Battery ohmic loss `R_0·I²`, W.
    pub p_bat_loss: f64,
    /// Step-mean voltage across the battery's polarisation branches, V (0 without).
    pub u_p: f64,
    /// Power into the polarisation branches `Ū_p·I`, W: dissipated in their resistances or
    /// held in their capacitances (0 without).
    pub p_pol: f64,
    /// Load power, W.
    pub p_loads: f64,
}

/// A case's flows with a `bus: BusFlows` field read as their bus flows: `Deref<Target =
/// BusFlows>` (so `flows.t_ice` reads through) and `bus()`, written once for both cases.
macro_rules! bus_flows {
    ($flows:ty) => {
        impl core::ops::Deref for $flows {
            type Target = $crate::flows::BusFlows;
            fn deref(&self) -> &$crate::flows::BusFlows {
                &self.bus
            }
        }

        impl $flows {
            /// The bus flows, the part both cases share.
            pub fn bus(&self) -> $crate::flows::BusFlows {
                self.bus
            }
        }
    };
}
pub(crate) use bus_flows;
