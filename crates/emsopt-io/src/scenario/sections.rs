//! The scenario's sections as the file spells them: one struct per TOML table, its keys with
//! their units, its defaults (the paper's setting); [`super::Scenario`] holds them.

use emsopt_core::alternator::RPM;
use emsopt_core::alternator::{ClawPoleModel, CLAW_POLE_CUT_IN_SPEED_RPM, CLAW_POLE_MAX_SPEED_RPM};
use emsopt_core::case1::dp::DpSettings;
use emsopt_core::case1::dp_polarised::DpPolarisedSettings;
use emsopt_core::case1::dp_rate::DpRateSettings;
use emsopt_core::case1::opti::Opti1Settings;
use emsopt_core::case2::dp::Dp2Settings;
use emsopt_core::case2::{Bl2Settings, Rt2Gains};
use emsopt_core::engine::{FuelCutRule, ZeroFuelTorque};
use emsopt_core::gearbox::{
    Gearbox, ShiftRule, ASSUMED_HYSTERESIS_KMH, ASSUMED_MIN_ENGINE_SPEED_RPM,
    EU_65_2012_UPSHIFT_KMH,
};
use emsopt_core::lambda_control::PiGains;
use emsopt_core::loads::{Drawn, EscGenerator, ESC_MAX_ENGINE_SPEED_RPM};
use emsopt_core::minimiser::DualSearchGrid;
use emsopt_core::minimiser::SearchGrid;
use emsopt_core::strategy::{Case, Method, Strategy};
use emsopt_core::vehicle::{Resistance, Vehicle};
use serde::{Deserialize, Serialize};

/// `[cycle]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CycleSection {
    /// Bundled cycle name or CSV path (`time_s`, `speed_kmh` or `speed_mps`, optional
    /// `gear`, `grade_pct`).
    pub source: String,
    /// Smoothing of a logged speed, the standard deviation of a zero-phase Gaussian kernel
    /// over time, s, applied before the cycle is resampled and its acceleration taken
    /// (0: off, the default; the bundled regulatory cycles need none).
    pub smoothing_s: f64,
    /// The longest step between two samples where the vehicle moves, s: a longer one is an
    /// error (a gap in a log); at standstill on both sides a gap is bridged as standstill.
    pub max_gap_s: f64,
    /// A distance-based cycle's driver (VECTO's `<s>`, `<v>`, `<stop>`): the strongest
    /// acceleration towards a higher target speed, m/s² (ASSUMED 1.0).
    pub driver_accel_mps2: f64,
    /// The strongest deceleration towards a lower target or a stop, m/s² (ASSUMED 1.0).
    pub driver_decel_mps2: f64,
}

impl CycleSection {
    /// The driver a distance-based cycle is driven by.
    pub fn driver(&self) -> emsopt_core::driver::DriverModel {
        emsopt_core::driver::DriverModel {
            accel_mps2: self.driver_accel_mps2,
            decel_mps2: self.driver_decel_mps2,
        }
    }
}

impl Default for CycleSection {
    fn default() -> Self {
        let d = emsopt_core::driver::DriverModel::default();
        CycleSection {
            source: "artemis_rural_road".into(),
            smoothing_s: 0.0,
            max_gap_s: 5.0,
            driver_accel_mps2: d.accel_mps2,
            driver_decel_mps2: d.decel_mps2,
        }
    }
}

/// `[gearbox]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GearboxSection {
    /// Gear ratios, gear 1 first.
    pub ratios: Vec<f64>,
    /// Final drive ratio.
    pub final_drive: f64,
    /// Efficiency, –.
    pub efficiency: f64,
    /// Shift rule for cycles without a gear column.
    pub shift: ShiftSection,
}

impl Default for GearboxSection {
    fn default() -> Self {
        let g = Gearbox::default();
        GearboxSection {
            ratios: g.ratios,
            final_drive: g.final_drive,
            efficiency: g.efficiency,
            shift: ShiftSection::default(),
        }
    }
}

/// `[gearbox.shift]`: the shift rule in the units shift tables use (km/h, rpm);
/// [`ShiftRule`] in SI.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ShiftSection {
    /// Upshift speed from gear k to k+1, km/h (one per gear but the top one).
    pub upshift_kmh: Vec<f64>,
    /// Downshift happens this far below the upshift speed, km/h.
    pub hysteresis_kmh: f64,
    /// Lowest engine speed with the clutch closed in gears ≥ 2, rpm.
    pub min_engine_speed_rpm: f64,
}

impl Default for ShiftSection {
    fn default() -> Self {
        ShiftSection {
            upshift_kmh: EU_65_2012_UPSHIFT_KMH.to_vec(),
            hysteresis_kmh: ASSUMED_HYSTERESIS_KMH,
            min_engine_speed_rpm: ASSUMED_MIN_ENGINE_SPEED_RPM,
        }
    }
}

impl ShiftSection {
    /// The rule in SI.
    pub fn rule(&self) -> ShiftRule {
        ShiftRule::from_edge_units(
            &self.upshift_kmh,
            self.hysteresis_kmh,
            self.min_engine_speed_rpm,
        )
    }

    /// Checks the section, in its own units, against a gearbox of `gears` gears.
    pub fn validate(&self, gears: u8) -> emsopt_core::Result<()> {
        let bad = |name: String, value: f64, problem: &str| emsopt_core::Error::Parameter {
            name,
            value,
            problem: problem.into(),
        };
        if self.upshift_kmh.len() + 1 != gears as usize {
            return Err(bad(
                "upshift_kmh".into(),
                self.upshift_kmh.len() as f64,
                &format!("a {gears}-speed gearbox needs {} upshift speeds", gears - 1),
            ));
        }
        for (i, &v) in self.upshift_kmh.iter().enumerate() {
            if !(v.is_finite() && v > 0.0) || (i > 0 && v <= self.upshift_kmh[i - 1]) {
                return Err(bad(
                    format!("upshift_kmh[{i}]"),
                    v,
                    "upshift speeds must be positive and increasing",
                ));
            }
        }
        if !(self.hysteresis_kmh.is_finite() && self.hysteresis_kmh >= 0.0) {
            return Err(bad(
                "hysteresis_kmh".into(),
                self.hysteresis_kmh,
                "must be ≥ 0",
            ));
        }
        if !(self.min_engine_speed_rpm.is_finite() && self.min_engine_speed_rpm >= 0.0) {
            return Err(bad(
                "min_engine_speed_rpm".into(),
                self.min_engine_speed_rpm,
                "must be ≥ 0",
            ));
        }
        Ok(())
    }
}

/// `[engine]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EngineSection {
    /// Bundled engine (SI95, SI41, SI63) or a map CSV path.
    pub source: String,
    /// Torque-limits CSV path; required when `source` is a path.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub torque_limits: Option<String>,
    /// Idle speed, rpm (ADVISOR PTC_CONV: 800).
    pub idle_speed_rpm: f64,
    /// Fuel cut-off speed, rpm (assumed).
    pub fuel_cut_speed_rpm: f64,
    /// Which torques let the fuel be cut: `"closed_throttle"` (at or below the
    /// closed-throttle torque, part throttle on the Willans line above it; spec section 1)
    /// or `"non_positive_torque"` (the first revision's rule, any torque ≤ 0, kept for
    /// comparison).
    pub fuel_cut_rule: FuelCutRule,
    /// Where the zero-fuel (motoring) torque comes from: `"map"` (the Willans line of the
    /// map's two lightest rows extrapolated to zero fuel, per speed node: one engine from
    /// zero fuel to the map; spec section 1) or `"closed_throttle_table"` (the limits file's
    /// closed-throttle column, ADVISOR's motoring correlation; for SI95 it lets the engine
    /// beat its own map at light load, kept for comparison).
    pub zero_fuel_torque: ZeroFuelTorque,
    /// What the ECU does with the throttle while the fuel is cut in overrun:
    /// `"throttle_closed"` (the engine drags at its zero-fuel torque) or `"throttle_open"`
    /// (opened to cut the pumping loss: it drags at `open_throttle_drag_share` of it).
    pub overrun: OverrunPolicy,
    /// With `overrun = "throttle_open"`: the friction's share of the motoring torque, in
    /// (0, 1] (ASSUMED 0.6: pumping is roughly 40 % of the motoring loss at closed throttle).
    pub open_throttle_drag_share: f64,
    /// Lower heating value, MJ/kg (ADVISOR: 42.6).
    pub lhv_mj_per_kg: f64,
    /// Fuel density, kg/L (ADVISOR: 0.749).
    pub fuel_density_kg_per_l: f64,
    /// Pollutants priced in the cost the energy management minimises (paper Remark 1),
    /// kg of fuel per kg of HC, CO, NOx; all 0 (the cost is the fuel) unless set. Needs an
    /// engine whose map carries HC/CO/NOx (bundled: SI41, SI63).
    pub emission_weights: emsopt_core::engine::EmissionWeights,
}

impl Default for EngineSection {
    fn default() -> Self {
        EngineSection {
            source: "SI95".into(),
            torque_limits: None,
            idle_speed_rpm: 800.0,
            fuel_cut_speed_rpm: 1100.0,
            fuel_cut_rule: FuelCutRule::ClosedThrottle,
            zero_fuel_torque: ZeroFuelTorque::Map,
            overrun: OverrunPolicy::ThrottleClosed,
            open_throttle_drag_share: 0.6,
            lhv_mj_per_kg: 42.6,
            fuel_density_kg_per_l: 0.749,
            emission_weights: Default::default(),
        }
    }
}

/// `engine.overrun`: the ECU's throttle while the fuel is cut.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OverrunPolicy {
    /// Closed: the engine drags at its zero-fuel torque.
    ThrottleClosed,
    /// Opened to cut the pumping loss: it drags at `open_throttle_drag_share` of it.
    ThrottleOpen,
}

/// `[alternator]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AlternatorSection {
    /// Pulley ratio ω_alt/ω_ice (assumed: 2.5, so 6000 rpm at the engine is 15000 rpm).
    pub pulley_ratio: f64,
    /// Measured efficiency map CSV (`speed_rpm`, `current_a`, `efficiency`); with
    /// `max_current`, replaces the claw-pole model.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub efficiency_map: Option<String>,
    /// Measured maximum-current CSV (`speed_rpm`, `max_current_a`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_current: Option<String>,
    /// Largest rate of rise of the alternator current, A/s (the regulator's load-response
    /// control; a fall is free), applied by every strategy; left out: no limit (the
    /// default, no public figure for a default exists). DP does not model it and refuses
    /// to run with it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub current_rate_limit_a_per_s: Option<f64>,
    /// Whether the alternator's regulator holds the bus inside
    /// `[regulator_min_v, regulator_max_v]` (on by default: the 14 V net); off, the
    /// alternator is the paper's current source and the bus goes where the battery takes it.
    pub regulated: bool,
    /// The regulator's highest bus voltage, V: no charge current may lift the battery's
    /// terminals above it within a step, so the charge a polarising battery takes decays as
    /// it polarises. ASSUMED 15.0 V, the top of the window LIN-controlled alternators are
    /// commanded in on a 14 V net (docs/model.md).
    pub regulator_max_v: f64,
    /// The regulator's lowest bus voltage, V: while the alternator delivers short of a limit
    /// (its maximum, its rate ceiling, the engine's full load), the bus (the step's mean
    /// voltage) stays at or above it, so a step's admissible alternator currents are
    /// `{0} ∪ [I_min, I_hi]` (the regulator either de-excites or holds the window). ASSUMED
    /// 12.8 V, the bottom of that window.
    pub regulator_min_v: f64,
    /// The output voltage the measured map holds at, V (ISO 8854 / EU 2017/785: 14.3 V);
    /// its losses are applied at the actual bus voltage. The claw-pole model's is its
    /// `nominal_voltage_v`.
    pub map_voltage_v: f64,
    /// The assumed loss model, used when no map is given.
    pub claw_pole: ClawPoleSection,
}

impl Default for AlternatorSection {
    fn default() -> Self {
        AlternatorSection {
            pulley_ratio: 2.5,
            efficiency_map: None,
            max_current: None,
            current_rate_limit_a_per_s: None,
            regulated: true,
            regulator_max_v: 15.0,
            regulator_min_v: 12.8,
            map_voltage_v: 14.3,
            claw_pole: ClawPoleSection::default(),
        }
    }
}

/// `[alternator.claw_pole]`: the assumed claw-pole loss model with its speeds in rpm, as a
/// datasheet gives them; [`ClawPoleModel`] in SI.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ClawPoleSection {
    /// Rated current at 6000 rpm, A (assumed).
    pub rated_current_a: f64,
    /// Cut-in speed, rpm (ADVISOR GC_14VCP_CUSTOM: 1300).
    pub cut_in_speed_rpm: f64,
    /// Highest shaft speed, rpm (assumed).
    pub max_speed_rpm: f64,
    /// Exponent p of the maximum-current curve (assumed).
    pub shape_exponent: f64,
    /// Forward drop of one rectifier diode, V; two conduct at a time (assumed).
    pub diode_drop_v: f64,
    /// Equivalent stator resistance seen from the DC side, Ω, before calibration (assumed).
    pub stator_resistance_ohm: f64,
    /// Field power at full excitation, W, before calibration (assumed).
    pub field_power_w: f64,
    /// Iron loss at 6000 rpm and full flux, W, before calibration (assumed).
    pub iron_loss_w: f64,
    /// Bearing friction at 6000 rpm, W, before calibration (assumed).
    pub friction_loss_w: f64,
    /// Windage at 6000 rpm, W, before calibration (assumed).
    pub windage_loss_w: f64,
    /// Voltage at which the map is defined, V (ISO 8854 test voltage 14.3 V).
    pub nominal_voltage_v: f64,
    /// Weighted efficiency the model is calibrated to (EU 2017/785 baseline 0.67).
    pub target_efficiency: f64,
}

impl Default for ClawPoleSection {
    /// Core's [`ClawPoleModel::default`], its speeds in rpm as core states them.
    fn default() -> Self {
        let m = ClawPoleModel::default();
        ClawPoleSection {
            rated_current_a: m.rated_current_a,
            cut_in_speed_rpm: CLAW_POLE_CUT_IN_SPEED_RPM,
            max_speed_rpm: CLAW_POLE_MAX_SPEED_RPM,
            shape_exponent: m.shape_exponent,
            diode_drop_v: m.diode_drop_v,
            stator_resistance_ohm: m.stator_resistance_ohm,
            field_power_w: m.field_power_w,
            iron_loss_w: m.iron_loss_w,
            friction_loss_w: m.friction_loss_w,
            windage_loss_w: m.windage_loss_w,
            nominal_voltage_v: m.nominal_voltage_v,
            target_efficiency: m.target_efficiency,
        }
    }
}

impl ClawPoleSection {
    /// The model in SI.
    pub fn model(&self) -> ClawPoleModel {
        ClawPoleModel {
            rated_current_a: self.rated_current_a,
            cut_in_speed_radps: self.cut_in_speed_rpm * RPM,
            max_speed_radps: self.max_speed_rpm * RPM,
            shape_exponent: self.shape_exponent,
            diode_drop_v: self.diode_drop_v,
            stator_resistance_ohm: self.stator_resistance_ohm,
            field_power_w: self.field_power_w,
            iron_loss_w: self.iron_loss_w,
            friction_loss_w: self.friction_loss_w,
            windage_loss_w: self.windage_loss_w,
            nominal_voltage_v: self.nominal_voltage_v,
            target_efficiency: self.target_efficiency,
        }
    }

    /// Checks the speeds in rpm (the model checks the rest, and its SI speeds again).
    pub fn validate(&self) -> emsopt_core::Result<()> {
        let bad = |name: &str, value: f64, problem: &str| emsopt_core::Error::Parameter {
            name: name.into(),
            value,
            problem: problem.into(),
        };
        for (name, v) in [
            ("claw_pole.cut_in_speed_rpm", self.cut_in_speed_rpm),
            ("claw_pole.max_speed_rpm", self.max_speed_rpm),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(name, v, "must be positive"));
            }
        }
        if self.cut_in_speed_rpm >= 1800.0 || self.max_speed_rpm <= 10000.0 {
            return Err(bad(
                "claw_pole.cut_in_speed_rpm / max_speed_rpm",
                self.cut_in_speed_rpm,
                "the ISO 8854 points 1800..10000 rpm must lie between cut-in and the highest speed",
            ));
        }
        Ok(())
    }
}

/// `[battery]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BatterySection {
    /// Bundled battery (PB25, PB28, PB65, PB85) or a CSV path (`soc`, `voc_v`, `r_dis_ohm`,
    /// `r_chg_ohm`).
    pub source: String,
    /// Capacity the table belongs to, Ah; required for a CSV path.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub table_capacity_ah: Option<f64>,
    /// Capacity to resize to, Ah (resistances scale inversely). Assumed default: 70 Ah,
    /// a common size for a car with heavy electrical loads.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub capacity_ah: Option<f64>,
    /// Lowest SOC, %.
    pub soc_min_pct: f64,
    /// Highest SOC, %.
    pub soc_max_pct: f64,
    /// Strongest charge current (negative), A.
    pub current_min_a: f64,
    /// Strongest discharge current, A.
    pub current_max_a: f64,
    /// Coulombic efficiency of charging, (0, 1]: the share of a charge that is stored.
    /// Left out: the bundled battery's figure (ADVISOR's `ess_coulombic_eff`, in
    /// `battery_scalars.csv`); required for a battery file.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coulombic_efficiency: Option<f64>,
    /// Dynamic charge acceptance over SOC (the strongest charge current per Ah).
    pub charge_acceptance: ChargeAcceptance,
    /// The polarisation branch (off by default: `U_bat = U_oc − R·I`).
    pub polarisation: PolarisationSection,
}

/// `[battery.polarisation]`: two RC branches in series with the battery's resistance,
/// `dU_j/dt = (R_j·I − U_j)/τ_j`, `U_bat = U_oc − R·I − U_1 − U_2` (spec §2, third
/// revision): a fast one (seconds) and a slow one (minutes). The resistances are given per
/// unit of capacity (Ω·Ah, `R_j·Q`), so that they scale with `capacity_ah` as the table's
/// resistances do; a branch of zero resistance does nothing.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PolarisationSection {
    /// Whether the battery polarises (on by default; off: `U_bat = U_oc − R·I`, the paper's
    /// control model).
    pub enabled: bool,
    /// The fast branch's `R·Q` while charging, Ω·Ah.
    pub r_charge_ohm_ah: f64,
    /// The fast branch's `R·Q` while discharging, Ω·Ah.
    pub r_discharge_ohm_ah: f64,
    /// The fast branch's time constant, s.
    pub tau_s: f64,
    /// The slow branch's `R·Q` while charging, Ω·Ah.
    pub slow_r_charge_ohm_ah: f64,
    /// The slow branch's `R·Q` while discharging, Ω·Ah.
    pub slow_r_discharge_ohm_ah: f64,
    /// The slow branch's time constant, s.
    pub slow_tau_s: f64,
}

impl Default for PolarisationSection {
    /// ASSUMED, a judgement fitted to public statements of how a starter battery behaves
    /// (data/components/SOURCES.md): the fast branch so that a 0.3 A/Ah charge near 80 % SOC
    /// lifts the terminals to 14–15 V within seconds (at 70 Ah, 21 A, 12.7 V open-circuit:
    /// `R ≈ 1.7 V / 21 A ≈ 0.08 Ω`, 5.7 Ω·Ah, τ = 5 s), the slow one so that a charge held
    /// at 14.8 V keeps falling over minutes towards about 0.1 A/Ah (14 Ω·Ah, τ = 60 s); the
    /// discharge branches at the ohmic resistance's size (0.38 and 0.7 Ω·Ah).
    fn default() -> Self {
        PolarisationSection {
            enabled: true,
            r_charge_ohm_ah: 5.7,
            r_discharge_ohm_ah: 0.38,
            tau_s: 5.0,
            slow_r_charge_ohm_ah: 14.0,
            slow_r_discharge_ohm_ah: 0.7,
            slow_tau_s: 60.0,
        }
    }
}

/// `[battery.charge_acceptance]`: a static cap on the charge current a battery in service
/// accepts, per Ah of capacity, over SOC (linear between the points, held beyond them): an
/// option, off by default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ChargeAcceptance {
    /// Whether the static cap applies (off by default: on the regulated net the charge a
    /// battery takes follows from the regulator's top and its polarisation, which give the
    /// public dynamic charge acceptance figures; docs/model.md).
    pub enabled: bool,
    /// SOC points, %, increasing.
    pub soc_pct: Vec<f64>,
    /// Accepted charge current at each point, A/Ah (≥ 0).
    pub a_per_ah: Vec<f64>,
}

impl Default for ChargeAcceptance {
    /// ASSUMED, a judgement on public figures: a lead-acid starter battery in service
    /// accepts roughly 0.1–0.5 A/Ah at 70–90 % SOC in the dynamic charge acceptance test
    /// of EN 50342-6, falling towards full charge (see data/components/SOURCES.md).
    fn default() -> Self {
        ChargeAcceptance {
            enabled: false,
            soc_pct: vec![0.0, 50.0, 60.0, 70.0, 80.0, 90.0, 100.0],
            a_per_ah: vec![0.8, 0.8, 0.65, 0.5, 0.35, 0.2, 0.05],
        }
    }
}

impl Default for BatterySection {
    fn default() -> Self {
        BatterySection {
            source: "PB25".into(),
            table_capacity_ah: None,
            capacity_ah: Some(70.0),
            soc_min_pct: 40.0,
            soc_max_pct: 95.0,
            current_min_a: -150.0,
            current_max_a: 400.0,
            coulombic_efficiency: None,
            charge_acceptance: ChargeAcceptance::default(),
            polarisation: PolarisationSection::default(),
        }
    }
}

/// `[loads]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct LoadsSection {
    /// Auxiliary loads.
    pub aux: AuxSection,
    /// Electric supercharger.
    pub esc: EscSection,
}

/// `[loads.aux]`: one of `power_w`, `current_a` or `file`. A section that names none takes
/// the default power; the keys left out are not filled from the default, so that giving
/// `current_a` alone means a current-defined load.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AuxSection {
    /// Constant power drawn at the bus voltage, W. Default: the EU 2017/785 real-world
    /// electrical requirement of 750 W.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub power_w: Option<f64>,
    /// Constant current whatever the bus voltage, A (instead of `power_w`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub current_a: Option<f64>,
    /// A series CSV (`time_s` with `power_w` or `current_a`) instead of a constant.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
}

/// `[vehicle]`: the body and wheels in the units a scenario gives them (coast-down
/// coefficients per km/h, as WLTP type approval states them); [`Vehicle`] in SI.
///
/// The road load is given one of two ways: by the body's figures (`drag_coefficient`,
/// `frontal_area_m2`, `rolling_resistance`) or by coast-down coefficients (`f0_n`,
/// `f1_n_per_kmh`, `f2_n_per_kmh2`); one family complete, the other absent
/// ([`VehicleSection::resistance`]). A missing key takes the value of the ADVISOR small car
/// ([`Vehicle::advisor_small_car`]), unless the other family is given.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleSection {
    /// Test mass, kg.
    pub mass_kg: f64,
    /// Aerodynamic drag coefficient C_d, –.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drag_coefficient: Option<f64>,
    /// Frontal area A_f, m².
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frontal_area_m2: Option<f64>,
    /// Rolling resistance coefficient C_rr, –.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rolling_resistance: Option<f64>,
    /// Coast-down road load `F = f0 + f1·v + f2·v²` (v in km/h, flat road): f0, N.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f0_n: Option<f64>,
    /// Coast-down f1, N/(km/h).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f1_n_per_kmh: Option<f64>,
    /// Coast-down f2, N/(km/h)².
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f2_n_per_kmh2: Option<f64>,
    /// Wheel rolling radius r_w, m.
    pub wheel_radius_m: f64,
    /// Rotating inertia J_rot referred to the wheels, kg·m².
    pub rotating_inertia_kgm2: f64,
    /// Air density ρ_air, kg/m³.
    pub air_density_kgm3: f64,
    /// Gravitational acceleration g, m/s².
    pub gravity_mps2: f64,
}

/// The keys of the two ways to give the road load ([`VehicleSection`]).
pub const ROAD_LOAD_FAMILIES: [[&str; 3]; 2] = [
    ["drag_coefficient", "frontal_area_m2", "rolling_resistance"],
    ["f0_n", "f1_n_per_kmh", "f2_n_per_kmh2"],
];

impl Default for VehicleSection {
    fn default() -> Self {
        VehicleSection::from(&Vehicle::advisor_small_car())
    }
}

impl From<&Vehicle> for VehicleSection {
    /// The section of a vehicle in SI (coast-down coefficients back per km/h).
    fn from(v: &Vehicle) -> Self {
        let (body, coast) = match v.resistance {
            Resistance::Body {
                drag_coefficient,
                frontal_area_m2,
                rolling_resistance,
            } => (
                [drag_coefficient, frontal_area_m2, rolling_resistance].map(Some),
                [None; 3],
            ),
            Resistance::CoastDown {
                f0_n,
                f1_n_per_mps,
                f2_n_per_mps2,
            } => (
                [None; 3],
                [f0_n, f1_n_per_mps / 3.6, f2_n_per_mps2 / (3.6 * 3.6)].map(Some),
            ),
        };
        VehicleSection {
            mass_kg: v.mass_kg,
            drag_coefficient: body[0],
            frontal_area_m2: body[1],
            rolling_resistance: body[2],
            f0_n: coast[0],
            f1_n_per_kmh: coast[1],
            f2_n_per_kmh2: coast[2],
            wheel_radius_m: v.wheel_radius_m,
            rotating_inertia_kgm2: v.rotating_inertia_kgm2,
            air_density_kgm3: v.air_density_kgm3,
            gravity_mps2: v.gravity_mps2,
        }
    }
}

impl VehicleSection {
    fn families(&self) -> [[Option<f64>; 3]; 2] {
        [
            [
                self.drag_coefficient,
                self.frontal_area_m2,
                self.rolling_resistance,
            ],
            [self.f0_n, self.f1_n_per_kmh, self.f2_n_per_kmh2],
        ]
    }

    /// The road load in SI, or the error that names the family's key: one family of
    /// [`ROAD_LOAD_FAMILIES`] complete, the other absent, every figure finite and ≥ 0.
    pub fn resistance(&self) -> emsopt_core::Result<Resistance> {
        use emsopt_core::Error;
        let fam = self.families();
        let given = |f: usize| fam[f].iter().any(Option::is_some);
        let name = |f: usize, j: usize| ROAD_LOAD_FAMILIES[f][j];
        let choose = "the road load is given either by drag_coefficient, frontal_area_m2 and rolling_resistance or by the coast-down coefficients f0_n, f1_n_per_kmh and f2_n_per_kmh2 (f1 may be 0)";
        if given(0) && given(1) {
            let a = fam[0].iter().position(Option::is_some).unwrap_or(0);
            let b = fam[1].iter().position(Option::is_some).unwrap_or(0);
            return Err(Error::Setting {
                name: name(1, b).into(),
                problem: format!(
                    "given together with {}: {choose}; keep one family",
                    name(0, a)
                ),
            });
        }
        let f = usize::from(given(1));
        if let Some(j) = fam[f].iter().position(Option::is_none) {
            return Err(Error::Setting {
                name: name(f, j).into(),
                problem: format!("missing: {choose}"),
            });
        }
        let [a, b, c] = fam[f].map(|v| v.unwrap_or(0.0));
        for (j, v) in [a, b, c].into_iter().enumerate() {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::Parameter {
                    name: name(f, j).into(),
                    value: v,
                    problem: "must be a non-negative number".into(),
                });
            }
        }
        Ok(if f == 0 {
            Resistance::Body {
                drag_coefficient: a,
                frontal_area_m2: b,
                rolling_resistance: c,
            }
        } else {
            Resistance::CoastDown {
                f0_n: a,
                f1_n_per_mps: b * 3.6,
                f2_n_per_mps2: c * (3.6 * 3.6),
            }
        })
    }

    /// The vehicle in SI, checked.
    pub fn vehicle(&self) -> emsopt_core::Result<Vehicle> {
        let v = Vehicle {
            mass_kg: self.mass_kg,
            resistance: self.resistance()?,
            wheel_radius_m: self.wheel_radius_m,
            rotating_inertia_kgm2: self.rotating_inertia_kgm2,
            air_density_kgm3: self.air_density_kgm3,
            gravity_mps2: self.gravity_mps2,
        };
        v.validate()?;
        Ok(v)
    }
}

/// Sections whose keys come in alternative families, of which a scenario gives one: a value
/// for a key of one family (in the user's file or a sweep's) removes the other families'
/// keys from the base it completes. The vehicle's are [`ROAD_LOAD_FAMILIES`].
pub const ALTERNATIVE_KEYS: &[(&str, &[&[&str]])] = &[
    ("loads.aux", &[&["power_w"], &["current_a"], &["file"]]),
    ("vehicle", &[&ROAD_LOAD_FAMILIES[0], &ROAD_LOAD_FAMILIES[1]]),
];

/// The keys (their last part, in the same section) of the families that rival `key`'s
/// (dotted) in [`ALTERNATIVE_KEYS`].
pub(super) fn rivals(key: &str) -> impl Iterator<Item = &'static str> + '_ {
    let (section, name) = key.rsplit_once('.').unwrap_or(("", key));
    ALTERNATIVE_KEYS
        .iter()
        .filter(move |(s, families)| *s == section && families.iter().any(|f| f.contains(&name)))
        .flat_map(move |(_, families)| families.iter().filter(move |f| !f.contains(&name)))
        .flat_map(|f| f.iter().copied())
}

/// The EU 2017/785 real-world electrical requirement, W.
pub const DEFAULT_AUX_POWER_W: f64 = 750.0;

impl Default for AuxSection {
    fn default() -> Self {
        AuxSection {
            power_w: Some(DEFAULT_AUX_POWER_W),
            current_a: None,
            file: None,
        }
    }
}

/// `[loads.esc]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EscSection {
    /// `"generator"` (the assumed tip-in model), `"off"`, or a CSV path (`time_s`,
    /// `current_a`).
    pub source: String,
    /// Settings of the generator.
    pub generator: EscGeneratorSection,
}

impl Default for EscSection {
    fn default() -> Self {
        EscSection {
            source: "generator".into(),
            generator: EscGeneratorSection::default(),
        }
    }
}

/// `[loads.esc.generator]`: the assumed eSC generator with its speed in rpm;
/// [`EscGenerator`] in SI.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EscGeneratorSection {
    /// Electrical power of the eSC while it runs, W.
    pub power_w: f64,
    /// `"power"`: the eSC draws `power_w` at its bus voltage; `"current"`: it draws the
    /// current `power_w/nominal_voltage_v` at any voltage (the first revision's load).
    pub drawn_as: Drawn,
    /// Voltage that turns the power into a current with `drawn_as = "current"`, V.
    pub nominal_voltage_v: f64,
    /// Burst length, s.
    pub duration_s: f64,
    /// Fires when the demanded engine torque exceeds this fraction of full load, –.
    pub load_threshold: f64,
    /// … and the engine runs below this speed, rpm.
    pub max_engine_speed_rpm: f64,
    /// Shortest time from the end of one burst to the start of the next, s.
    pub recovery_s: f64,
}

impl Default for EscGeneratorSection {
    /// Core's [`EscGenerator::default`], its speed in rpm as core states it.
    fn default() -> Self {
        let g = EscGenerator::default();
        EscGeneratorSection {
            power_w: g.power_w,
            drawn_as: g.drawn_as,
            nominal_voltage_v: g.nominal_voltage_v,
            duration_s: g.duration_s,
            load_threshold: g.load_threshold,
            max_engine_speed_rpm: ESC_MAX_ENGINE_SPEED_RPM,
            recovery_s: g.recovery_s,
        }
    }
}

impl EscGeneratorSection {
    /// The generator in SI.
    pub fn generator(&self) -> EscGenerator {
        EscGenerator {
            power_w: self.power_w,
            drawn_as: self.drawn_as,
            nominal_voltage_v: self.nominal_voltage_v,
            duration_s: self.duration_s,
            load_threshold: self.load_threshold,
            max_engine_speed_radps: self.max_engine_speed_rpm * RPM,
            recovery_s: self.recovery_s,
        }
    }

    /// Checks the section: its speed in rpm, then the generator's SI figures.
    pub fn validate(&self) -> emsopt_core::Result<()> {
        let n = self.max_engine_speed_rpm;
        if !(n.is_finite() && n >= 0.0) {
            return Err(emsopt_core::Error::Parameter {
                name: "max_engine_speed_rpm".into(),
                value: n,
                problem: "must be a finite, non-negative number".into(),
            });
        }
        self.generator().validate()
    }
}

/// `[initial]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InitialSection {
    /// Battery SOC at the start in case study 1, % (the paper's figures: about 80 %).
    pub soc_case1_pct: f64,
    /// Battery SOC at the start in case study 2, % (the paper's figures: about 90 %).
    pub soc_case2_pct: f64,
    /// Supercapacitor voltage at the start in case study 2, V (ASSUMED 15.8 V: in the window
    /// the regulated bus leaves it, from the floor at the regulator's top plus the margin,
    /// 15.1 V, to the rated 16.0 V, high enough that an eSC burst (6 kJ) fits above the floor
    /// with the DC/DC's help).
    pub supercap_voltage_v: f64,
}

impl Default for InitialSection {
    fn default() -> Self {
        InitialSection {
            soc_case1_pct: 80.0,
            soc_case2_pct: 90.0,
            supercap_voltage_v: 15.8,
        }
    }
}

/// `[start_stop]`: the engine stopped at standstill, the battery carrying the net, and the
/// restart's cranking (docs/model.md, "Start-stop"). Every figure is ASSUMED unless its
/// line says otherwise (data/components/SOURCES.md, "Start-stop").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StartStopSection {
    /// Whether the car stops its engine at standstill (false: it idles, the paper's car).
    pub enabled: bool,
    /// Standing time before the engine may stop, s (ASSUMED 2 s).
    pub delay_s: f64,
    /// The baselines' (BL1, BL2) lowest SOC to stop the engine or keep it stopped, % (ASSUMED
    /// 60 %).
    pub min_soc_pct: f64,
    /// Lowest bus voltage a cranking may leave, V (ASSUMED 8.0 V).
    pub min_cranking_voltage_v: f64,
    /// Starter current while cranking a warm engine, A (ASSUMED 250 A).
    pub crank_current_a: f64,
    /// Cranking time of a warm restart, s (ASSUMED 0.4 s; at most a time step).
    pub crank_duration_s: f64,
    /// Restart fuel as seconds of idle fuel, s (10 s: US DOE / Argonne National Laboratory,
    /// 2013: idling longer than about 10 s uses more fuel than a restart).
    pub restart_idle_s: f64,
    /// The standstill RT1 and RT2, which cannot know its length, weigh a stop against, s (ASSUMED
    /// 20 s).
    pub expected_standstill_s: f64,
    /// How OPTI1, RT1, OPTI2 and RT2 decide the stops: `"optimal"` (by the Hamiltonian, with
    /// the alternator current) or `"rule"` (the baselines' rule, to measure what the optimal
    /// decision adds). DP1 and DP2 always decide by their cost to go.
    pub decision: emsopt_core::start_stop::StopDecision,
}

impl Default for StartStopSection {
    fn default() -> Self {
        StartStopSection {
            enabled: false,
            delay_s: 2.0,
            min_soc_pct: 60.0,
            min_cranking_voltage_v: 8.0,
            crank_current_a: 250.0,
            crank_duration_s: 0.4,
            restart_idle_s: 10.0,
            expected_standstill_s: 20.0,
            decision: emsopt_core::start_stop::StopDecision::Optimal,
        }
    }
}

/// `[strategies]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StrategiesSection {
    /// Which to run, in order: any of BL1, OPTI1, RT1, DP1 (case 1), BL2, OPTI2, RT2, DP2
    /// (case 2), in any letter case.
    pub run: Vec<Strategy>,
    /// BL1's rule.
    pub bl1: Bl1Section,
    /// Step-wise search grid of the PMP-based strategies.
    pub grid: SearchGrid,
    /// OPTI1 shooting.
    pub opti1: Opti1Section,
    /// RT1 λ-control gains (on the equivalence factor s1).
    pub rt1: PiGains,
    /// BL2 hysteresis rule.
    pub bl2: Bl2Settings,
    /// 2-D search grid of the case-2 PMP strategies.
    pub grid2: DualSearchGrid,
    /// RT2 gains: the battery loop on s1 and the supercapacitor loop on s2.
    pub rt2: Rt2Gains,
    /// OPTI2 shooting (about 2.6 s on the default scenario).
    pub opti2: Opti2Section,
    /// DP1 grids (`DP1` in `run`, or `emsopt run --with-dp`).
    pub dp: DpSection,
    /// DP2 grids (`DP2` in `run`, or `--with-dp` when a case-2 strategy runs).
    pub dp2: Dp2Section,
    /// DP1's grids when the alternator has a rate limit (SOC × previous current).
    pub dp_rate: DpRateSection,
    /// DP1's grids on a polarising battery (SOC × each branch's voltage).
    pub dp_polarised: DpPolarisedSection,
}

/// `[strategies.bl1]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Bl1Section {
    /// How the alternator serves the bus: `"setpoint"`, the paper's BL1 ("tries to maintain
    /// a constant alternator voltage"), the regulator holding the bus at `setpoint_v`; or
    /// `"loads"`, the alternator supplying the loads as they come with the battery idle (the
    /// first revisions' BL1, which never recharges).
    pub rule: emsopt_core::case1::BusRule,
    /// The bus voltage BL1's regulator holds, V (ASSUMED 14.3 V: no public figure for this
    /// car; the ISO 8854 test voltage of alternators).
    pub setpoint_v: f64,
}

impl Bl1Section {
    /// The set point BL1 holds, V; `None` under the `"loads"` rule.
    pub fn setpoint(&self) -> Option<f64> {
        (self.rule == emsopt_core::case1::BusRule::Setpoint).then_some(self.setpoint_v)
    }
}

impl Default for Bl1Section {
    fn default() -> Self {
        Bl1Section {
            rule: emsopt_core::case1::BusRule::Setpoint,
            setpoint_v: 14.3,
        }
    }
}

/// `[strategies.opti2]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Opti2Section {
    /// Penalty weight λd of Θ(U_c), W/V².
    pub lambda_d: f64,
    /// Shooting on s1: stop when |ΔSOC| ≤ this, % SOC.
    pub tolerance_soc_pct: f64,
    /// Shooting on each piece's s2: stop when U_c at its end is within this, V.
    pub tolerance_u_c_v: f64,
    /// First bracket on s1 (used when the warm start is off or fails).
    pub bracket_s1: [f64; 2],
    /// First bracket on s2 for a piece not seen in the previous s1 trial.
    pub bracket_s2: [f64; 2],
    /// Start the s1 search at case study 1's optimum ± this (0: off, use bracket_s1).
    pub s1_warm_half_width: f64,
    /// Aimed searches (secant steps from the warm starts) instead of brackets around them:
    /// the same optimum within the tolerances, in fewer passes where they succeed (off by
    /// default: where one fails, the bracketed searches run after it).
    pub aim: bool,
    /// Most s1 trials.
    pub max_s1_evaluations: usize,
    /// Most passes of one piece's s2 shooting.
    pub max_s2_evaluations: usize,
}

impl Default for Opti2Section {
    fn default() -> Self {
        Opti2Section {
            lambda_d: 0.0,
            tolerance_soc_pct: 0.01,
            tolerance_u_c_v: 0.01,
            bracket_s1: [2.0, 4.0],
            bracket_s2: [2.0, 4.0],
            s1_warm_half_width: 0.01,
            aim: false,
            max_s1_evaluations: 60,
            max_s2_evaluations: 60,
        }
    }
}

impl StrategiesSection {
    /// Whether `strategy` is in `run`.
    pub fn runs(&self, strategy: Strategy) -> bool {
        self.run.contains(&strategy)
    }

    /// Whether a strategy of `case` is in `run`.
    pub fn runs_case(&self, case: Case) -> bool {
        self.run.iter().any(|s| s.case == case)
    }

    /// Adds the DP of every case that `run` holds a strategy of (`emsopt run --with-dp`), but
    /// those whose grid does not carry the plant's states: DP2 under an alternator rate limit
    /// or with a polarising battery; DP1 under the rate limit together with a polarising
    /// battery or start-stop. Returns the DPs left out for that reason.
    pub fn add_dp(
        &mut self,
        rate_limited: bool,
        polarised: bool,
        start_stop: bool,
    ) -> Vec<Strategy> {
        let mut left_out = Vec::new();
        for case in Case::ALL {
            let dp = Strategy::new(Method::DynamicProgramming, case);
            if !self.runs_case(case) || self.runs(dp) {
                continue;
            }
            let left = match case {
                Case::Single => rate_limited && (polarised || start_stop),
                Case::Dual => polarised || rate_limited,
            };
            if left {
                left_out.push(dp);
            } else {
                self.run.push(dp);
            }
        }
        left_out
    }
}

impl Default for StrategiesSection {
    fn default() -> Self {
        StrategiesSection {
            run: vec![
                Strategy::BL1,
                Strategy::OPTI1,
                Strategy::RT1,
                Strategy::BL2,
                Strategy::OPTI2,
                Strategy::RT2,
            ],
            bl1: Bl1Section::default(),
            grid: SearchGrid::default(),
            opti1: Opti1Section::default(),
            // Tuned on WLTC 3b, NEDC, UDDS, HWFET and Artemis Urban, never on the Artemis
            // Rural Road: `cargo run --release -p emsopt-io --example tune_rt1`.
            rt1: PiGains {
                s0: 3.8,
                kp: 320.0,
                ki: 0.1,
            },
            bl2: Bl2Settings::default(),
            grid2: DualSearchGrid::default(),
            rt2: Rt2Gains::default(),
            opti2: Opti2Section::default(),
            dp: DpSection::default(),
            dp2: Dp2Section::default(),
            dp_rate: DpRateSection::default(),
            dp_polarised: DpPolarisedSection::default(),
        }
    }
}

/// `[strategies.dp]`: DP1 over SOC, in the scenario's units ([`DpSettings`] in SI).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DpSection {
    /// SOC grid points (≥ 3).
    pub soc_points: usize,
    /// Half-width of the SOC band around SOC(0), % SOC (clipped to the battery limits).
    pub band_pct: f64,
    /// Candidate alternator currents per step, both bounds included.
    pub control_points: usize,
    /// Largest equivalence factor the terminal cost is stiff against.
    pub s_max: f64,
    /// Largest end-point shift that factor may cause, % SOC.
    pub end_tolerance_pct: f64,
}

impl Default for DpSection {
    fn default() -> Self {
        DpSection {
            soc_points: 1001,
            band_pct: 4.0,
            control_points: 101,
            s_max: 5.0,
            end_tolerance_pct: 0.005,
        }
    }
}

impl DpSection {
    /// The settings in SI (SOC as a fraction).
    pub fn settings(&self) -> DpSettings {
        DpSettings {
            soc_points: self.soc_points,
            band: self.band_pct / 100.0,
            control_points: self.control_points,
            s_max: self.s_max,
            end_tolerance: self.end_tolerance_pct / 100.0,
        }
    }
}

/// `[strategies.dp2]`: DP2 over SOC × U_c, in the scenario's units ([`Dp2Settings`] in SI).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Dp2Section {
    /// SOC grid points (≥ 3).
    pub soc_points: usize,
    /// Half-width of the SOC band around SOC(0), % SOC.
    pub band_pct: f64,
    /// U_c grid points over the supercapacitor's hard limits (≥ 3).
    pub u_c_points: usize,
    /// Alternator currents per step.
    pub alt_points: usize,
    /// DC/DC output currents per step.
    pub dc_points: usize,
    /// Largest equivalence factor the terminal cost is stiff against.
    pub s_max: f64,
    /// Largest end-point shift of SOC that factor may cause, % SOC.
    pub end_tolerance_pct: f64,
    /// Largest end-point shift of U_c it may cause, V.
    pub end_tolerance_v: f64,
}

impl Default for Dp2Section {
    fn default() -> Self {
        Dp2Section {
            soc_points: 41,
            band_pct: 1.5,
            u_c_points: 41,
            alt_points: 21,
            dc_points: 11,
            s_max: 5.0,
            end_tolerance_pct: 0.005,
            end_tolerance_v: 0.01,
        }
    }
}

impl Dp2Section {
    /// The settings in SI (SOC as a fraction).
    pub fn settings(&self) -> Dp2Settings {
        Dp2Settings {
            soc_points: self.soc_points,
            band: self.band_pct / 100.0,
            u_c_points: self.u_c_points,
            alt_points: self.alt_points,
            dc_points: self.dc_points,
            s_max: self.s_max,
            end_tolerance: self.end_tolerance_pct / 100.0,
            end_tolerance_v: self.end_tolerance_v,
        }
    }
}

/// `[strategies.dp_rate]`: the rate-limited DP1 over SOC × the previous current, in the
/// scenario's units ([`DpRateSettings`] in SI).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DpRateSection {
    /// SOC grid points (≥ 3).
    pub soc_points: usize,
    /// Half-width of the SOC band around SOC(0), % SOC (clipped to the battery limits).
    pub band_pct: f64,
    /// Points of the previous-current grid over `0..I_top` (≥ 3); also the grid controls.
    pub current_points: usize,
    /// Largest equivalence factor the terminal cost is stiff against.
    pub s_max: f64,
    /// Largest end-point shift that factor may cause, % SOC.
    pub end_tolerance_pct: f64,
}

impl Default for DpRateSection {
    fn default() -> Self {
        DpRateSection {
            soc_points: 251,
            band_pct: 4.0,
            current_points: 76,
            s_max: 5.0,
            end_tolerance_pct: 0.005,
        }
    }
}

impl DpRateSection {
    /// The settings in SI (SOC as a fraction).
    pub fn settings(&self) -> DpRateSettings {
        DpRateSettings {
            soc_points: self.soc_points,
            band: self.band_pct / 100.0,
            current_points: self.current_points,
            s_max: self.s_max,
            end_tolerance: self.end_tolerance_pct / 100.0,
        }
    }
}

/// `[strategies.dp_polarised]`: DP1 over SOC × the polarisation, in the scenario's units
/// ([`DpPolarisedSettings`] in SI).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DpPolarisedSection {
    /// SOC grid points (≥ 3).
    pub soc_points: usize,
    /// Half-width of the SOC band around SOC(0), % SOC (clipped to the battery limits).
    pub band_pct: f64,
    /// Grid points per active polarisation branch (≥ 3).
    pub polarisation_points: usize,
    /// Candidate alternator currents per state, both bounds included (≥ 2).
    pub control_points: usize,
    /// Largest equivalence factor the terminal cost is stiff against.
    pub s_max: f64,
    /// Largest end-point shift that factor may cause, % SOC.
    pub end_tolerance_pct: f64,
}

impl Default for DpPolarisedSection {
    fn default() -> Self {
        DpPolarisedSection {
            soc_points: 81,
            band_pct: 1.0,
            polarisation_points: 11,
            control_points: 51,
            s_max: 5.0,
            end_tolerance_pct: 0.005,
        }
    }
}

impl DpPolarisedSection {
    /// The settings in SI (SOC as a fraction).
    pub fn settings(&self) -> DpPolarisedSettings {
        DpPolarisedSettings {
            soc_points: self.soc_points,
            band: self.band_pct / 100.0,
            polarisation_points: self.polarisation_points,
            control_points: self.control_points,
            s_max: self.s_max,
            end_tolerance: self.end_tolerance_pct / 100.0,
        }
    }
}

/// `[strategies.opti1]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Opti1Section {
    /// Stop when |ΔSOC| ≤ this, % SOC.
    pub tolerance_soc_pct: f64,
    /// First bracket on the equivalence factor s1.
    pub initial_bracket: [f64; 2],
    /// Most full passes of the cycle the shooting makes (after the envelope passes).
    pub max_evaluations: usize,
    /// Passes at the root of the envelope of the pass before, before the shooting takes
    /// over (0: shooting only; see `emsopt_core::envelope`).
    pub envelope_passes: usize,
}

impl Default for Opti1Section {
    fn default() -> Self {
        let o = Opti1Settings::default();
        let d = o.shooting;
        Opti1Section {
            tolerance_soc_pct: d.tolerance * 100.0,
            initial_bracket: d.initial_bracket,
            max_evaluations: d.max_evaluations,
            envelope_passes: o.envelope_passes,
        }
    }
}
