//! The scenario file (TOML): every part of a study as data. Any key left out takes the
//! default of the paper's setting on the Artemis Rural Road ([`Scenario::default`], printed
//! in full by `emsopt scenario show`); unknown keys are errors. Parts that name data take
//! a bundled name, or a path (relative to the scenario file) ending in `.csv`.

use crate::bundled::{self, Bundled};
use crate::csvio::CsvFile;
use crate::error::{Error, Result};
use crate::readers::{self, BatteryEdge, EngineSpecEdge};
use emsopt_core::alternator::{Alternator, ClawPoleModel};
use emsopt_core::battery::Battery;
use emsopt_core::case1::bl1::Bl1Strategy;
use emsopt_core::case1::dp::Dp1Strategy;
use emsopt_core::case1::opti::{Opti1Settings, Opti1Strategy};
use emsopt_core::case1::rt1::Rt1Strategy;
use emsopt_core::case2::bl2::Bl2Strategy;
use emsopt_core::case2::dp::Dp2Strategy;
use emsopt_core::case2::opti::Opti2Strategy;
use emsopt_core::case2::rt2::Rt2Strategy;
use emsopt_core::case2::{Bl2Settings, Rt2Gains};
use emsopt_core::cycle::Cycle;
use emsopt_core::drive::{Drive, LoadProfile, Powertrain};
use emsopt_core::engine::{Engine, FuelCutRule, Overrun, ZeroFuelTorque};
use emsopt_core::error::Number;
use emsopt_core::gearbox::{Gearbox, ShiftRule};
use emsopt_core::lambda_control::PiGains;
use emsopt_core::loads::{Drawn, EscGenerator};
use emsopt_core::minimiser::DualSearchGrid;
use emsopt_core::minimiser::SearchGrid;
use emsopt_core::shooting::ShootingSettings;
use emsopt_core::strategy::{Case, Method, Strategy};
use emsopt_core::study::{Model, Solve, Start};
use emsopt_core::supercap::{Dcdc, Supercap, Validate};
use emsopt_core::vehicle::{Vehicle, ROAD_LOAD_FAMILIES};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A whole study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// Name, for outputs.
    pub name: String,
    /// Free text.
    pub description: String,
    /// Simulation step, s (the cycle is interpolated when finer than its own).
    pub time_step_s: f64,
    /// The drive cycle.
    pub cycle: CycleSection,
    /// Body and wheels.
    pub vehicle: Vehicle,
    /// A vehicle file read in place of the `[vehicle]` table (path relative to the
    /// scenario): a TOML file with the keys of `[vehicle]` or a FASTSim 3 vehicle YAML
    /// ([`read_vehicle`]); `emsopt scenario show` prints its values inline.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub vehicle_file: Option<String>,
    /// Gearbox and shift rule.
    pub gearbox: GearboxSection,
    /// Engine.
    pub engine: EngineSection,
    /// Alternator.
    pub alternator: AlternatorSection,
    /// Battery.
    pub battery: BatterySection,
    /// Loads.
    pub loads: LoadsSection,
    /// Supercapacitor (case study 2).
    pub supercap: Supercap,
    /// DC/DC converter (case study 2).
    pub dcdc: Dcdc,
    /// Initial states.
    pub initial: InitialSection,
    /// Strategies to run and their settings.
    pub strategies: StrategiesSection,
    /// Start-stop: the engine off at standstill (off by default, as in the paper).
    pub start_stop: StartStopSection,
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            name: "paper_artemis_rural".into(),
            description: "The setting of Nguyen, Lauber, Dambrine (2014) with public data: \
                ADVISOR small car and Saturn 1.9 L engine on the Artemis Rural Road, \
                assumed claw-pole alternator and eSC load."
                .into(),
            time_step_s: 1.0,
            cycle: CycleSection::default(),
            vehicle: Vehicle::default(),
            vehicle_file: None,
            gearbox: GearboxSection::default(),
            engine: EngineSection::default(),
            alternator: AlternatorSection::default(),
            battery: BatterySection::default(),
            loads: LoadsSection::default(),
            supercap: Supercap::default(),
            dcdc: Dcdc::default(),
            initial: InitialSection::default(),
            strategies: StrategiesSection::default(),
            start_stop: StartStopSection::default(),
        }
    }
}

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
    pub shift: ShiftRule,
}

impl Default for GearboxSection {
    fn default() -> Self {
        let g = Gearbox::default();
        GearboxSection {
            ratios: g.ratios,
            final_drive: g.final_drive,
            efficiency: g.efficiency,
            shift: ShiftRule::default(),
        }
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

/// The provenance line of an engine's zero-fuel torque and overrun policy.
fn zero_fuel_provenance(engine: &Engine) -> String {
    let nodes = engine.min_torque.axis().nodes().len();
    let t = engine.min_torque.values();
    let (lo, hi) = t
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let source = match engine.zero_fuel {
        ZeroFuelTorque::Map if engine.zero_fuel_from_map == nodes => {
            "the map's own Willans line (its two lightest rows) extrapolated to zero fuel at every speed".to_string()
        }
        ZeroFuelTorque::Map => format!(
            "the map's own Willans line at {} of {nodes} speeds, the closed-throttle table at the others (the map's rows there do not reach zero fuel below zero torque)",
            engine.zero_fuel_from_map
        ),
        ZeroFuelTorque::ClosedThrottleTable => "the torque-limits file's closed-throttle column (engine.zero_fuel_torque = \"closed_throttle_table\", for comparison: below the map's own line the engine beats its map at light load)".to_string(),
    };
    let overrun = match engine.overrun {
        Overrun::ThrottleClosed => "the throttle closed (engine.overrun = \"throttle_closed\"): the engine drags at its zero-fuel torque".to_string(),
        Overrun::ThrottleOpen { drag_share } => format!(
            "the throttle opened to cut pumping (engine.overrun = \"throttle_open\"): the engine drags at {drag_share} of its zero-fuel torque (ASSUMED share)"
        ),
    };
    format!(
        "engine zero-fuel torque: {source}; in overrun {overrun}; drag with the fuel cut {lo:.1} to {hi:.1} N·m"
    )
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
    pub claw_pole: ClawPoleModel,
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
            claw_pole: ClawPoleModel::default(),
        }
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

/// Sections whose keys come in alternative families, of which a scenario gives one: a value
/// for a key of one family (in the user's file or a sweep's) removes the other families'
/// keys from the base it completes. The vehicle's are the core's [`ROAD_LOAD_FAMILIES`].
pub const ALTERNATIVE_KEYS: &[(&str, &[&[&str]])] = &[
    ("loads.aux", &[&["power_w"], &["current_a"], &["file"]]),
    ("vehicle", &[&ROAD_LOAD_FAMILIES[0], &ROAD_LOAD_FAMILIES[1]]),
];

/// The keys (their last part, in the same section) of the families that rival `key`'s
/// (dotted) in [`ALTERNATIVE_KEYS`].
fn rivals(key: &str) -> impl Iterator<Item = &'static str> + '_ {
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
    pub generator: EscGenerator,
}

impl Default for EscSection {
    fn default() -> Self {
        EscSection {
            source: "generator".into(),
            generator: EscGenerator::default(),
        }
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
    pub dp: emsopt_core::case1::dp::DpSettings,
    /// DP2 grids (`DP2` in `run`, or `--with-dp` when a case-2 strategy runs).
    pub dp2: emsopt_core::case2::dp::Dp2Settings,
    /// DP1's grids when the alternator has a rate limit (SOC × previous current).
    pub dp_rate: emsopt_core::case1::dp_rate::DpRateSettings,
    /// DP1's grids on a polarising battery (SOC × each branch's voltage).
    pub dp_polarised: emsopt_core::case1::dp_polarised::DpPolarisedSettings,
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
            dp: emsopt_core::case1::dp::DpSettings::default(),
            dp2: emsopt_core::case2::dp::Dp2Settings::default(),
            dp_rate: emsopt_core::case1::dp_rate::DpRateSettings::default(),
            dp_polarised: emsopt_core::case1::dp_polarised::DpPolarisedSettings::default(),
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

/// A resolver's part, its provenance lines added to `provenance`.
fn take<T>(provenance: &mut Vec<String>, (part, lines): (T, Vec<String>)) -> T {
    provenance.extend(lines);
    part
}

/// Resolves a scenario's sections into model parts: each resolver reads its section (and
/// the files it names, relative to `base`) and returns the part with its provenance lines.
struct Resolver<'a> {
    /// Where the scenario came from, for errors.
    label: &'a str,
    /// The folder its paths are relative to.
    base: &'a Path,
}

impl Resolver<'_> {
    /// `[start_stop]` at `time_step_s`: the system's figures in SI, `None` when off.
    fn start_stop(
        &self,
        s: &StartStopSection,
        time_step_s: f64,
    ) -> Result<(Option<emsopt_core::drive::StartStop>, Vec<String>)> {
        if !s.enabled {
            return Ok((None, Vec::new()));
        }
        for (key, v, lo, hi, what) in [
            (
                "delay_s",
                s.delay_s,
                0.0,
                3600.0,
                "a standing time in [0, 3600] s",
            ),
            (
                "min_soc_pct",
                s.min_soc_pct,
                0.0,
                100.0,
                "an SOC in [0, 100] %",
            ),
            (
                "min_cranking_voltage_v",
                s.min_cranking_voltage_v,
                0.0,
                16.0,
                "a voltage in [0, 16] V",
            ),
            (
                "crank_current_a",
                s.crank_current_a,
                0.0,
                2000.0,
                "a starter current in [0, 2000] A",
            ),
            (
                "crank_duration_s",
                s.crank_duration_s,
                0.0,
                time_step_s,
                "a cranking time in [0, time_step_s] s: the crank lies within one step",
            ),
            (
                "restart_idle_s",
                s.restart_idle_s,
                0.0,
                600.0,
                "seconds of idle fuel in [0, 600] s",
            ),
            (
                "expected_standstill_s",
                s.expected_standstill_s,
                0.0,
                3600.0,
                "a standing time in [0, 3600] s",
            ),
        ] {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return Err(Error::Scenario {
                    path: self.label.into(),
                    problem: format!("start_stop.{key} = {}: must be {what}", Number(v)),
                });
            }
        }
        let provenance = vec![format!(
            "start-stop: engine off at standstill after {} s; cranking {} A for {} s, the bus held at or above {} V; restart fuel {} s of idle (US DOE / Argonne 2013); delay, currents, voltage floor, the baselines' {} % SOC floor, RT1's and RT2's expected {} s standstill and (case 2) the DC/DC idle while stopped ASSUMED; OPTI1, RT1, OPTI2 and RT2 decide the stops by {}, DP1 and DP2 by their cost to go",
            s.delay_s, s.crank_current_a, s.crank_duration_s, s.min_cranking_voltage_v, s.restart_idle_s, s.min_soc_pct, s.expected_standstill_s,
            match s.decision {
                emsopt_core::start_stop::StopDecision::Optimal => "the Hamiltonian",
                emsopt_core::start_stop::StopDecision::Rule => "the baselines' rule",
            }
        )];
        Ok((
            Some(emsopt_core::drive::StartStop {
                delay_s: s.delay_s,
                min_soc: s.min_soc_pct / 100.0,
                min_cranking_voltage_v: s.min_cranking_voltage_v,
                crank_current_a: s.crank_current_a,
                crank_duration_s: s.crank_duration_s,
                restart_idle_s: s.restart_idle_s,
                expected_standstill_s: s.expected_standstill_s,
                decision: s.decision,
            }),
            provenance,
        ))
    }

    /// A data path of the scenario, relative to its folder.
    fn path(&self, p: &str) -> PathBuf {
        self.base.join(p)
    }

    /// `[cycle]` at `time_step_s`: the cycle read, resampled when the step is not its own.
    fn cycle(&self, section: &CycleSection, time_step_s: f64) -> Result<(Cycle, Vec<String>)> {
        let label = self.label;
        let mut provenance = Vec::new();
        for (key, a) in [
            ("cycle.driver_accel_mps2", section.driver_accel_mps2),
            ("cycle.driver_decel_mps2", section.driver_decel_mps2),
        ] {
            if !(a.is_finite() && a > 0.0 && a <= 10.0) {
                return Err(Error::Scenario {
                    path: label.into(),
                    problem: format!(
                        "{key} = {}: must lie in (0, 10] m/s² (a driver's acceleration or braking)",
                        Number(a)
                    ),
                });
            }
        }
        let (raw, from) =
            read_cycle_with(&section.source, self.base, "cycle.source", section.driver())?;
        provenance.push(from);
        let gap = section.max_gap_s;
        if !(gap.is_finite() && gap > 0.0) {
            return Err(Error::Scenario {
                path: label.into(),
                problem: format!(
                    "cycle.max_gap_s = {}: must be a finite time > 0, s",
                    Number(gap)
                ),
            });
        }
        if let Some((at, dt)) = raw.moving_gap(gap) {
            return Err(Error::Scenario {
                path: label.into(),
                problem: format!(
                    "cycle.source: a {dt:.3} s gap between samples at t = {at} s while the vehicle moves (cycle.max_gap_s = {gap}): fix the log, or set cycle.max_gap_s above {dt:.3} to bridge it by linear interpolation"
                ),
            });
        }
        let sampling = raw.sampling();
        if !sampling.is_even() || sampling.first_s != 0.0 {
            provenance.push(format!(
                "cycle sampling: {} samples from t = {} s, steps {:.3}–{:.3} s (median {:.3} s; the longest at t = {} s, within cycle.max_gap_s = {gap} s); resampled to time_step_s by linear interpolation",
                sampling.samples,
                sampling.first_s,
                sampling.min_step_s,
                sampling.max_step_s,
                sampling.median_step_s,
                sampling.max_step_at_s
            ));
        }
        let raw = raw
            .smoothed(section.smoothing_s)
            .map_err(Error::model_in(label, "cycle"))?;
        if section.smoothing_s > 0.0 {
            provenance.push(format!(
                "cycle speed smoothed: zero-phase Gaussian kernel over time, σ = {} s (cycle.smoothing_s), before the cycle is resampled and its acceleration taken",
                section.smoothing_s
            ));
        }
        let cycle = if (time_step_s - 1.0).abs() < 1e-12
            && raw
                .time_s
                .windows(2)
                .all(|w| (w[1] - w[0] - 1.0).abs() < 1e-9)
        {
            raw
        } else {
            let c = raw
                .resample(time_step_s)
                .map_err(Error::model(format!("{label}: time_step_s")))?;
            // A step too coarse for the cycle loses it (5000 s on a 1081 s cycle keeps its
            // two ends, standing still): refuse rather than report a trip that was not driven.
            let (d0, d1) = (raw.distance_m(), c.distance_m());
            if (d1 - d0).abs() > 0.01 * d0 {
                return Err(Error::Scenario {
                    path: label.into(),
                    problem: format!(
                        "time_step_s = {}: the resampled cycle covers {:.3} km of the cycle's {:.3} km (more than 1 % lost); choose a step that resolves the cycle (its samples are {:.3} s apart at the finest)",
                        time_step_s,
                        d1 / 1e3,
                        d0 / 1e3,
                        raw.time_s
                            .windows(2)
                            .map(|w| w[1] - w[0])
                            .fold(f64::INFINITY, f64::min)
                    ),
                });
            }
            c
        };

        if cycle.len() > emsopt_core::cycle::MAX_SAMPLES {
            return Err(Error::Scenario {
                path: label.into(),
                problem: format!(
                    "cycle {}: {} samples, more than {} (a run keeps about 4 KB per step: {:.1} GB); split the trip or choose a coarser time_step_s",
                    section.source,
                    cycle.len(),
                    emsopt_core::cycle::MAX_SAMPLES,
                    cycle.len() as f64 * 4e3 / 1e9
                ),
            });
        }
        Ok((cycle, provenance))
    }

    /// `[engine]`: the maps (bundled or files) and the fuel cut-off rule.
    fn engine(&self, section: &EngineSection) -> Result<(Engine, Vec<String>)> {
        let label = self.label;
        let mut provenance = Vec::new();
        let e = section;
        // Checked in the scenario's units first: the model checks its SI fields again.
        for (key, v, ok, what) in [
            (
                "idle_speed_rpm",
                e.idle_speed_rpm,
                e.idle_speed_rpm > 0.0,
                "a positive speed",
            ),
            (
                "fuel_cut_speed_rpm",
                e.fuel_cut_speed_rpm,
                e.fuel_cut_speed_rpm >= 0.0,
                "a speed ≥ 0",
            ),
            (
                "lhv_mj_per_kg",
                e.lhv_mj_per_kg,
                e.lhv_mj_per_kg > 0.0,
                "positive",
            ),
            (
                "open_throttle_drag_share",
                e.open_throttle_drag_share,
                e.open_throttle_drag_share > 0.0 && e.open_throttle_drag_share <= 1.0,
                "in (0, 1]: the friction's share of the motoring torque",
            ),
            (
                "fuel_density_kg_per_l",
                e.fuel_density_kg_per_l,
                e.fuel_density_kg_per_l > 0.0,
                "positive",
            ),
        ] {
            if !(ok && v.is_finite()) {
                return Err(Error::Scenario {
                    path: label.into(),
                    problem: format!("engine.{key} = {v}: must be {what}"),
                });
            }
        }
        let spec = EngineSpecEdge {
            name: e.source.clone(),
            idle_speed_rpm: e.idle_speed_rpm,
            fuel_cut_speed_rpm: e.fuel_cut_speed_rpm,
            lhv_mj_per_kg: e.lhv_mj_per_kg,
            fuel_density_kg_per_l: e.fuel_density_kg_per_l,
            zero_fuel: e.zero_fuel_torque,
            overrun: match e.overrun {
                OverrunPolicy::ThrottleClosed => Overrun::ThrottleClosed,
                OverrunPolicy::ThrottleOpen => Overrun::ThrottleOpen {
                    drag_share: e.open_throttle_drag_share,
                },
            },
        };
        let mut engine: Engine = if DataRef::is_file(&e.source) {
            let limits = e.torque_limits.as_ref().ok_or_else(|| Error::Scenario {
                path: label.into(),
                problem: "engine.torque_limits: a map file needs a torque-limits file (speed_rpm, max_torque_nm, min_torque_nm)".into(),
            })?;
            provenance.push(format!("engine: {} with {} (user files)", e.source, limits));
            readers::engine(
                &CsvFile::read(&self.path(&e.source))?,
                &CsvFile::read(&self.path(limits))?,
                spec,
            )?
        } else {
            let names: Vec<Bundled> = bundled::ENGINES.iter().map(|(m, _)| *m).collect();
            let m = lookup(&names, &e.source, "engine.source", "engine", ".csv")?;
            let (map, lim) = bundled::ENGINES
                .iter()
                .find(|(x, _)| x.name == m.name)
                .copied()
                .ok_or_else(|| Error::Scenario {
                    path: label.into(),
                    problem: format!("engine.source: '{}' has no torque limits", m.name),
                })?;
            provenance.push(format!(
                "engine: {} — public data, {}; torque below the map's lowest row and closed-throttle torque: documented extensions (see docs/model.md)",
                map.name, map.provenance
            ));
            readers::engine(
                &CsvFile::parse(&format!("bundled:{}", map.file), map.text)?,
                &CsvFile::parse(&format!("bundled:{}", lim.file), lim.text)?,
                spec,
            )?
        };

        engine.fuel_cut_rule = e.fuel_cut_rule;
        engine.emission_weights = e.emission_weights;
        engine
            .cost_map()
            .map_err(Error::model_in(label, "emission_weights"))?;
        if e.emission_weights.any() {
            let [hc, co, nox] = e.emission_weights.as_array();
            provenance.push(format!(
                "cost: fuel + {hc}·HC + {co}·CO + {nox}·NOx (kg of fuel per kg, engine.emission_weights; paper Remark 1): every optimising strategy minimises it"
            ));
        }
        provenance.push(zero_fuel_provenance(&engine));
        provenance.push(match e.fuel_cut_rule {
            FuelCutRule::ClosedThrottle => "fuel cut-off: at or below the closed-throttle torque T_ice,min(ω), part throttle on the Willans line between it and zero torque (engine.fuel_cut_rule = \"closed_throttle\")".to_string(),
            FuelCutRule::NonPositiveTorque => "fuel cut-off: at any engine torque ≤ 0, the first revision's rule that counts alternator energy in gentle decelerations as free (engine.fuel_cut_rule = \"non_positive_torque\", for comparison only)".to_string(),
        });
        Ok((engine, provenance))
    }

    /// `[alternator]`: a measured map, or the assumed claw-pole model; the rate limit.
    fn alternator(&self, section: &AlternatorSection) -> Result<(Alternator, Vec<String>)> {
        let label = self.label;
        let mut provenance = Vec::new();
        let a = section;
        let alternator: Alternator = match (&a.efficiency_map, &a.max_current) {
            (Some(m), Some(c)) => {
                provenance.push(format!("alternator: measured map {m} and {c} (user files)"));
                readers::alternator(&CsvFile::read(&self.path(m))?, &CsvFile::read(&self.path(c))?, a.pulley_ratio, a.map_voltage_v)?
            }
            (None, None) => {
                provenance.push(format!(
                    "alternator: ASSUMED claw-pole loss model ({:.0} A rated, calibrated to the EU 2017/785 weighted efficiency {:.2}); no public map exists",
                    a.claw_pole.rated_current_a, a.claw_pole.target_efficiency
                ));
                a.claw_pole
                    .build(a.pulley_ratio)
                    .map_err(Error::model(format!("{label}: alternator")))?
            }
            _ => {
                return Err(Error::Scenario {
                    path: label.into(),
                    problem: "alternator: give both efficiency_map and max_current, or neither (then the assumed claw-pole model is used)".into(),
                })
            }
        };

        let alternator = alternator
            .with_rate_limit(a.current_rate_limit_a_per_s)
            .and_then(|a2| {
                if a.regulated {
                    a2.with_regulator(Some(a.regulator_min_v), Some(a.regulator_max_v))
                } else {
                    Ok(a2)
                }
            })
            .map_err(Error::model(format!("{label}: alternator")))?;
        let d = AlternatorSection::default();
        if !a.regulated
            && (a.regulator_min_v != d.regulator_min_v || a.regulator_max_v != d.regulator_max_v)
        {
            return Err(Error::Scenario {
                path: label.into(),
                problem: "alternator: regulator_min_v or regulator_max_v given while alternator.regulated = false, so they would do nothing: set regulated = true, or leave them out".into(),
            });
        }
        provenance.push(if a.regulated {
            format!(
                "regulated bus: the regulator holds the bus inside [{}, {}] V (alternator.regulator_min_v, regulator_max_v; ASSUMED window of a LIN-controlled alternator): no charge lifts the battery's terminals above the top; while the alternator delivers short of a limit the bus stays at or above the bottom",
                a.regulator_min_v, a.regulator_max_v
            )
        } else {
            "unregulated bus: the alternator is a current source, the bus goes where the battery takes it (alternator.regulated = false; the paper's control model)".to_string()
        });
        if let Some(r) = a.current_rate_limit_a_per_s {
            provenance.push(format!(
                "alternator current rate limit: rises of at most {r} A/s, falls free (alternator.current_rate_limit_a_per_s; ASSUMED load-response control, no public figure): every strategy respects it; OPTI with a constant co-state is then no longer exact; DP1 runs over SOC × current ([strategies.dp_rate]) as the reference, DP2 does not model it"
            ));
        }
        Ok((alternator, provenance))
    }

    /// `[battery]`: its table (bundled or a file), size, limits and charge acceptance.
    fn battery(&self, section: &BatterySection) -> Result<(Battery, Vec<String>)> {
        let label = self.label;
        let mut provenance = Vec::new();
        let b = section;
        let (csv, table_ah, coulombic) = if DataRef::is_file(&b.source) {
            let ah = b.table_capacity_ah.ok_or_else(|| Error::Scenario {
                path: label.into(),
                problem: "battery.table_capacity_ah: a battery file needs the capacity (Ah) its table belongs to".into(),
            })?;
            let eta = b.coulombic_efficiency.ok_or_else(|| Error::Scenario {
                path: label.into(),
                problem: "battery.coulombic_efficiency: a battery file needs its coulombic efficiency of charging (the share of a charge that is stored, e.g. 0.9 for ADVISOR's lead-acid batteries)".into(),
            })?;
            let csv = CsvFile::read(&self.path(&b.source))?;
            provenance.push(format!(
                "battery: {} (user file{})",
                b.source,
                csv.dialect_note()
            ));
            (csv, ah, eta)
        } else {
            let m = lookup(
                bundled::BATTERIES,
                &b.source,
                "battery.source",
                "battery",
                ".csv",
            )?;
            let scalars = CsvFile::parse(
                "bundled:components/battery_scalars.csv",
                bundled::BATTERY_SCALARS.text,
            )?;
            let ah = readers::bundled_capacity_ah(&scalars, m.file)?;
            let (eta, eta_from) = match b.coulombic_efficiency {
                Some(eta) => (eta, "battery.coulombic_efficiency"),
                None => (
                    readers::bundled_coulombic_efficiency(&scalars, m.file)?,
                    "the data file's ess_coulombic_eff",
                ),
            };
            provenance.push(format!(
                "battery: {} — public data, {}{}; coulombic efficiency {eta} ({eta_from})",
                m.name,
                m.provenance,
                b.capacity_ah.map_or(String::new(), |q| format!(
                    "; resized to {q} Ah (assumed), resistances scaled by {ah}/{q}"
                ))
            ));
            (
                CsvFile::parse(&format!("bundled:{}", m.file), m.text)?,
                ah,
                eta,
            )
        };
        let acc = &b.charge_acceptance;
        let given_off = |section: &str, what: &str| {
            Error::Scenario {
            path: label.into(),
            problem: format!(
                "{section}: {what} given while {section}.enabled = false, so they would do nothing: set enabled = true, or leave them out"
            ),
        }
        };
        let acc_default = ChargeAcceptance::default();
        if !acc.enabled
            && (acc.soc_pct != acc_default.soc_pct || acc.a_per_ah != acc_default.a_per_ah)
        {
            return Err(given_off(
                "battery.charge_acceptance",
                "soc_pct or a_per_ah",
            ));
        }
        if !b.polarisation.enabled
            && (PolarisationSection {
                enabled: true,
                ..b.polarisation.clone()
            }) != PolarisationSection::default()
        {
            return Err(given_off("battery.polarisation", "branch values"));
        }
        provenance.push(if !acc.enabled {
            "battery charge acceptance: no static cap (battery.charge_acceptance.enabled = false); the charge a battery takes is what the regulator's top lets in through the polarising battery".to_string()
        } else if *acc == (ChargeAcceptance { enabled: true, ..ChargeAcceptance::default() }) {
            "battery charge acceptance: static cap on, ASSUMED curve (0.8 A/Ah up to 50 % SOC, 0.5 at 70 %, 0.2 at 90 %, 0.05 full), a judgement on the EN 50342-6 dynamic charge acceptance range; no public curve for this battery".to_string()
        } else {
            "battery charge acceptance: static cap on, battery.charge_acceptance (user values)".to_string()
        });
        let battery = readers::battery(
            &csv,
            BatteryEdge {
                name: b.source.clone(),
                label: label.to_string(),
                table_capacity_ah: table_ah,
                capacity_ah: b.capacity_ah,
                soc_min_pct: b.soc_min_pct,
                soc_max_pct: b.soc_max_pct,
                current_min_a: b.current_min_a,
                current_max_a: b.current_max_a,
                coulombic_efficiency: coulombic,
                acceptance: b.charge_acceptance.enabled.then(|| {
                    (
                        b.charge_acceptance.soc_pct.clone(),
                        b.charge_acceptance.a_per_ah.clone(),
                    )
                }),
                polarisation: self.polarisation(&b.polarisation, table_ah)?,
            },
        )?;
        if b.polarisation.enabled {
            let pol = &b.polarisation;
            provenance.push(format!(
                "battery polarisation: two RC branches, R·Q = {} and {} Ω·Ah charging, {} and {} Ω·Ah discharging, τ = {} and {} s ({}); integrated exactly over each step",
                pol.r_charge_ohm_ah,
                pol.slow_r_charge_ohm_ah,
                pol.r_discharge_ohm_ah,
                pol.slow_r_discharge_ohm_ah,
                pol.tau_s,
                pol.slow_tau_s,
                if *pol == (PolarisationSection { enabled: true, ..PolarisationSection::default() }) {
                    "ASSUMED: fitted to a starter battery reaching 14–15 V within seconds of a 0.3 A/Ah charge near 80 % SOC and taking about 0.1 A/Ah after minutes at 14.8 V"
                } else {
                    "battery.polarisation, user values"
                }
            ));
        }
        Ok((battery, provenance))
    }

    /// `[battery.polarisation]` as the branch of a table of `table_ah` (Ah), its keys named
    /// in errors.
    fn polarisation(
        &self,
        p: &PolarisationSection,
        table_ah: f64,
    ) -> Result<Option<emsopt_core::battery::Polarisation>> {
        if !p.enabled {
            return Ok(None);
        }
        for (key, v, ok) in [
            (
                "r_charge_ohm_ah",
                p.r_charge_ohm_ah,
                p.r_charge_ohm_ah >= 0.0,
            ),
            (
                "r_discharge_ohm_ah",
                p.r_discharge_ohm_ah,
                p.r_discharge_ohm_ah >= 0.0,
            ),
            ("tau_s", p.tau_s, p.tau_s > 0.0),
            (
                "slow_r_charge_ohm_ah",
                p.slow_r_charge_ohm_ah,
                p.slow_r_charge_ohm_ah >= 0.0,
            ),
            (
                "slow_r_discharge_ohm_ah",
                p.slow_r_discharge_ohm_ah,
                p.slow_r_discharge_ohm_ah >= 0.0,
            ),
            ("slow_tau_s", p.slow_tau_s, p.slow_tau_s > 0.0),
        ] {
            if !(ok && v.is_finite()) {
                return Err(Error::Scenario {
                    path: self.label.into(),
                    problem: format!(
                        "battery.polarisation.{key} = {}: must be finite and {}",
                        Number(v),
                        if key.ends_with("tau_s") {
                            "> 0 (s)"
                        } else {
                            "≥ 0 (Ω·Ah)"
                        }
                    ),
                });
            }
        }
        let branch = |r_chg: f64, r_dis: f64, tau_s: f64| emsopt_core::battery::RcBranch {
            r_charge_ohm: r_chg / table_ah,
            r_discharge_ohm: r_dis / table_ah,
            tau_s,
        };
        Ok(Some(emsopt_core::battery::Polarisation {
            branches: [
                branch(p.r_charge_ohm_ah, p.r_discharge_ohm_ah, p.tau_s),
                branch(
                    p.slow_r_charge_ohm_ah,
                    p.slow_r_discharge_ohm_ah,
                    p.slow_tau_s,
                ),
            ],
        }))
    }

    /// `[loads]`: the auxiliary load and the eSC's.
    fn loads(&self, section: &LoadsSection) -> Result<((LoadProfile, LoadProfile), Vec<String>)> {
        let label = self.label;
        let mut provenance = Vec::new();
        let la = &section.aux;
        let bad = |key: &str, v: f64, unit: &str| Error::Scenario {
            path: label.into(),
            problem: format!("loads.aux.{key} = {v}: must be a finite number ≥ 0 {unit}"),
        };
        let aux = match (la.power_w, la.current_a, &la.file) {
            (None, None, Some(f)) => {
                let csv = CsvFile::read(&self.path(f))?;
                let (t, v, drawn) = readers::load_series(&csv)?;
                provenance.push(format!(
                    "auxiliary load: {f} (user file, drawn as a {}{})",
                    drawn.as_str(),
                    csv.dialect_note()
                ));
                load_series(t, v, drawn)
            }
            (p, None, None) => {
                let p = p.unwrap_or(DEFAULT_AUX_POWER_W);
                if !(p.is_finite() && p >= 0.0) {
                    return Err(bad("power_w", p, "W"));
                }
                provenance.push(format!(
                    "auxiliary load: constant {p:.0} W drawn at the bus voltage (assumed; default the EU 2017/785 real-world electrical requirement of 750 W)"
                ));
                LoadProfile::ConstantPower(p)
            }
            (None, Some(i), None) => {
                if !(i.is_finite() && i >= 0.0) {
                    return Err(bad("current_a", i, "A"));
                }
                provenance.push(format!(
                    "auxiliary load: constant {i:.2} A whatever the bus voltage (loads.aux.current_a)"
                ));
                LoadProfile::Constant(i)
            }
            _ => {
                return Err(Error::Scenario {
                    path: label.into(),
                    problem: "loads.aux: give one of power_w (W, drawn at the bus voltage), current_a (A) or file, not several".into(),
                })
            }
        };
        let esc = match section.esc.source.as_str() {
            "generator" => {
                let g = &section.esc.generator;
                let drawn = match g.drawn_as {
                    Drawn::Power => "drawn at the bus voltage".to_string(),
                    Drawn::Current => format!(
                        "drawn as {:.1} A whatever the voltage",
                        g.power_w / g.nominal_voltage_v
                    ),
                };
                provenance.push(format!(
                    "eSC load: ASSUMED tip-in generator ({:.0} W {drawn}, for {:.1} s above {:.0} % load below {:.0} rpm); no public eSC trace exists",
                    g.power_w, g.duration_s, g.load_threshold * 100.0, g.max_engine_speed_rpm
                ));
                g.validate()
                    .map_err(Error::model_in(label, "loads.esc.generator"))?;
                LoadProfile::Generator(g.clone())
            }
            "off" => {
                provenance.push("eSC load: off".into());
                LoadProfile::Constant(0.0)
            }
            f if DataRef::is_file(f) => {
                let csv = CsvFile::read(&self.path(f))?;
                let (t, v, drawn) = readers::load_series(&csv)?;
                provenance.push(format!(
                    "eSC load: {f} (user file, drawn as a {}{})",
                    drawn.as_str(),
                    csv.dialect_note()
                ));
                load_series(t, v, drawn)
            }
            other => {
                return Err(Error::Scenario {
                    path: label.into(),
                    problem: format!(
                        "loads.esc.source = '{other}': use \"generator\", \"off\" or a CSV path"
                    ),
                })
            }
        };
        Ok(((aux, esc), provenance))
    }
}

/// Sets the dotted key `a.b.c` in the scenario table `t` (every section written out, as
/// [`Scenario`] serialises); a value for one of [`ALTERNATIVE_KEYS`] replaces the others of
/// its group. The error names the key and the sections there are.
pub fn set_key(t: &mut toml::Table, key: &str, v: toml::Value) -> std::result::Result<(), String> {
    let parts: Vec<&str> = key.split('.').collect();
    let (leaf, parents) = parts.split_last().ok_or("empty key")?;
    let mut cur = t;
    for (i, part) in parents.iter().enumerate() {
        let known = cur.keys().cloned().collect::<Vec<_>>().join(", ");
        cur = match cur.get_mut(*part) {
            Some(toml::Value::Table(next)) => next,
            _ => {
                return Err(format!(
                    "`{key}`: `{}` is no section of the scenario; there are: {known}",
                    parts[..=i].join(".")
                ))
            }
        };
    }
    cur.insert(leaf.to_string(), v);
    // A value for one of a set of alternatives (a load's power or current, the road load's
    // figures or its coast-down coefficients) replaces the base's choice among them.
    for name in rivals(key) {
        cur.remove(name);
    }
    Ok(())
}

/// A reference to data in a scenario: a bundled item's name, or a file's path (relative to
/// the scenario file). A path ends in `.csv` or holds a `/` or `\\`; anything else is a
/// name. The one rule of `emsopt run`, `emsopt energy`, sweeps and the FMU.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DataRef<'a> {
    /// A bundled item (`emsopt list`).
    Bundled(&'a str),
    /// A file.
    File(&'a str),
}

impl<'a> DataRef<'a> {
    /// Whether `s` names a file (else a bundled item).
    pub fn is_file(s: &str) -> bool {
        matches!(DataRef::parse(s), DataRef::File(_))
    }

    /// What `s` refers to.
    pub fn parse(s: &'a str) -> Self {
        if s.ends_with(".csv") || s.ends_with(".vdri") || s.contains('/') || s.contains('\\') {
            DataRef::File(s)
        } else {
            DataRef::Bundled(s)
        }
    }
}

/// A drive cycle from `source` (a bundled name, or a CSV path relative to `base`) and its
/// provenance line; `field` names where `source` was given, for errors.
pub fn read_cycle(source: &str, base: &Path, field: &str) -> Result<(Cycle, String)> {
    read_cycle_with(
        source,
        base,
        field,
        emsopt_core::driver::DriverModel::default(),
    )
}

/// [`read_cycle`], a distance-based cycle driven by `driver`.
pub fn read_cycle_with(
    source: &str,
    base: &Path,
    field: &str,
    driver: emsopt_core::driver::DriverModel,
) -> Result<(Cycle, String)> {
    match DataRef::parse(source) {
        DataRef::File(f) => {
            let csv = CsvFile::read(&base.join(f))?;
            let name = Path::new(f)
                .file_stem()
                .map_or(f.to_string(), |s| s.to_string_lossy().into_owned());
            let unused = readers::cycle_unused_columns(&csv);
            let driven = if readers::is_distance_based(&csv) {
                format!(
                    "; a distance-based VECTO cycle driven into time by an ASSUMED driver accelerating at up to {} m/s² and braking at up to {} m/s² (cycle.driver_accel_mps2, driver_decel_mps2; no look-ahead coasting)",
                    driver.accel_mps2, driver.decel_mps2
                )
            } else {
                String::new()
            };
            Ok((
                readers::cycle_with(&csv, &name, driver)?,
                if unused.is_empty() {
                    format!("cycle: {f} (user file{}{driven})", csv.dialect_note())
                } else {
                    format!(
                        "cycle: {f} (user file{}{driven}; columns not used: {})",
                        csv.dialect_note(),
                        unused.join(", ")
                    )
                },
            ))
        }
        DataRef::Bundled(n) => {
            let b = lookup(bundled::CYCLES, n, field, "cycle", ".csv")?;
            let c = readers::cycle(
                &CsvFile::parse(&format!("bundled:{}", b.file), b.text)?,
                b.name,
            )?;
            Ok((
                c,
                format!("cycle: {} — public data, {}", b.name, b.provenance),
            ))
        }
    }
}

/// The formats a vehicle file is read in, by its extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum VehicleFormat {
    /// `.toml`: the keys of `[vehicle]`.
    Toml,
    /// `.yaml`, `.yml`: a FASTSim 3 vehicle.
    FastsimYaml,
}

impl VehicleFormat {
    fn of(path: &Path) -> Option<VehicleFormat> {
        if crate::fastsim::is_yaml(path) {
            return Some(VehicleFormat::FastsimYaml);
        }
        let ext = path.extension()?.to_str()?;
        ext.eq_ignore_ascii_case("toml")
            .then_some(VehicleFormat::Toml)
    }
}

/// A vehicle file, not yet validated, and a note when it is a peer's format: a TOML file
/// with the keys of `[vehicle]` (completed from the default vehicle as a scenario's
/// section is), or a FASTSim 3 vehicle YAML (`.yaml`, `.yml`: [`crate::fastsim`]). `action`
/// says what could not be read when it cannot (and names the option that gave it).
pub fn read_vehicle(path: &Path, action: &'static str) -> Result<(Vehicle, Option<String>)> {
    let label = path.display().to_string();
    let format = VehicleFormat::of(path).ok_or_else(|| Error::Scenario {
        path: label.clone(),
        problem: format!(
            "a vehicle file is read by its extension: .toml (the keys of [vehicle]) or .yaml/.yml (a FASTSim 3 vehicle); '{}' is neither. Rename it, or convert it (a FASTSim 2 CSV or a JSON file is not read)",
            crate::bounded::clip(
                &path
                    .extension()
                    .map_or(String::new(), |e| format!(".{}", e.to_string_lossy()))
            )
        ),
    })?;
    let text = crate::bounded::read_text(path, &crate::bounded::SCENARIO, action)?;
    if format == VehicleFormat::FastsimYaml {
        let (v, note) = crate::fastsim::vehicle(&label, &text)?;
        return Ok((v, Some(note)));
    }
    let bad = |e: toml::de::Error| Error::Scenario {
        path: label.clone(),
        problem: crate::bounded::toml_problem(&text, &e),
    };
    let user: toml::Table = toml::from_str(&text).map_err(bad)?;
    vehicle_merged(&user).map(|v| (v, None)).map_err(|e| {
        // The direct parse's error names the line of an unknown key or a wrong type.
        match toml::from_str::<Vehicle>(&text) {
            Err(direct) => bad(direct),
            Ok(_) => bad(e),
        }
    })
}

/// The keys of `[vehicle]` in `user` completed from the default vehicle, with
/// [`ALTERNATIVE_KEYS`]' rule (coast-down coefficients replace the body's figures).
fn vehicle_merged(user: &toml::Table) -> std::result::Result<Vehicle, toml::de::Error> {
    let mut base = toml::Table::try_from(Vehicle::default())
        .map_err(|e| <toml::de::Error as serde::de::Error>::custom(e.to_string()))?;
    merge_onto(&mut base, user, "vehicle");
    toml::Value::Table(base).try_into()
}

/// A vehicle file (`emsopt energy --vehicle`), read and checked; errors name the file.
/// With the note of [`read_vehicle`] for a peer's format.
pub fn read_vehicle_file(path: &Path) -> Result<(Vehicle, Option<String>)> {
    let (v, note) = read_vehicle(path, "cannot read the vehicle file (--vehicle)")?;
    v.validate()
        .map_err(Error::model(path.display().to_string()))?;
    Ok((v, note))
}

/// A vehicle from the keys of `[vehicle]` (the ADVISOR small car's values where a key is
/// left out, coast-down coefficients replacing the body's figures), checked; `label`
/// names it in errors.
pub fn vehicle_from_table(label: &str, t: toml::Table) -> Result<Vehicle> {
    let v = vehicle_merged(&t).map_err(|e: toml::de::Error| Error::Scenario {
        path: label.to_string(),
        problem: crate::bounded::clip_message(&e.to_string()),
    })?;
    v.validate().map_err(Error::model(label))?;
    Ok(v)
}

/// Calls `f` on every string in a TOML value, depth first.
pub fn for_each_string(v: &mut toml::Value, f: &mut impl FnMut(&mut String)) {
    match v {
        toml::Value::String(s) => f(s),
        toml::Value::Array(a) => a.iter_mut().for_each(|x| for_each_string(x, f)),
        toml::Value::Table(t) => t.iter_mut().for_each(|(_, x)| for_each_string(x, f)),
        _ => {}
    }
}

/// A causal controller's gains and set points, as [`Scenario::controller_settings`] gives
/// them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerSettings {
    /// The battery loop on s1 (RT1's, or RT2's battery loop).
    pub battery: PiGains,
    /// RT2's supercapacitor loop on s2 (unused by RT1).
    pub supercap: PiGains,
    /// SOC set point and initial SOC, fraction.
    pub soc: f64,
    /// Supercapacitor voltage set point and initial voltage, V (unused by RT1).
    pub u_c_v: f64,
}

/// A scenario resolved into model objects.
#[derive(Clone, Debug)]
pub struct Setup {
    /// The scenario as given, defaults filled.
    pub scenario: Scenario,
    /// Label of where it came from.
    pub label: String,
    /// The cycle, resampled to the time step.
    pub cycle: Cycle,
    /// Powertrain.
    pub powertrain: Powertrain,
    /// Battery.
    pub battery: Battery,
    /// The drive (cycle through powertrain, with loads).
    pub drive: Drive,
    /// The supercapacitor (case 2).
    pub supercap: Supercap,
    /// The DC/DC converter (case 2).
    pub dcdc: Dcdc,
    /// The initial states, SI.
    pub start: Start,
    /// The strategies `strategies.run` names, in its order, each with its settings.
    pub strategies: Vec<Arc<dyn Solve>>,
    /// Provenance lines for outputs.
    pub provenance: Vec<String>,
}

impl Setup {
    /// The resolved model, borrowed: what a study's strategies run on.
    pub fn model(&self) -> Model<'_> {
        Model {
            powertrain: &self.powertrain,
            drive: &self.drive,
            battery: &self.battery,
            supercap: &self.supercap,
            dcdc: &self.dcdc,
            start: self.start,
        }
    }

    /// RT1 with the scenario's gains and grid and the set point `soc0` (fraction), by
    /// [`Rt1Strategy::controller`], the one constructor of the law that the study, the C ABI,
    /// the FMU and Python call.
    pub fn rt1(&self, soc0: f64) -> emsopt_core::case1::Rt1 {
        self.scenario
            .strategies
            .rt1_strategy()
            .controller(&self.battery, soc0)
    }

    /// RT2 with the scenario's gains and grid, its set points the state of `start` (the
    /// net at the first step), by [`Rt2Strategy::controller`].
    pub fn rt2(&self, start: &emsopt_core::case2::DualNet) -> emsopt_core::case2::Rt2 {
        self.scenario.strategies.rt2_strategy().controller(start)
    }
}

impl StrategiesSection {
    /// RT1 with this section's gains and grid.
    pub fn rt1_strategy(&self) -> Rt1Strategy {
        Rt1Strategy {
            gains: self.rt1,
            grid: self.grid,
        }
    }

    /// RT2 with this section's gains and grid.
    pub fn rt2_strategy(&self) -> Rt2Strategy {
        Rt2Strategy {
            gains: self.rt2,
            grid: self.grid2,
        }
    }
}

impl Scenario {
    /// Parses scenario text; `label` names it in errors.
    ///
    /// Any key of any section may be left out and takes the default scenario's value at that
    /// place: a section given in part (`[strategies.rt1]` with only `kp`) is completed from
    /// the default, not from a type-wide default. A file that sets both `vehicle_file` and
    /// a `[vehicle]` section is refused (the file would silently replace the section).
    pub fn parse(label: &str, text: &str) -> Result<Scenario> {
        let bad = |e: toml::de::Error| Error::Scenario {
            path: label.to_string(),
            problem: crate::bounded::toml_problem(text, &e),
        };
        let user: toml::Table = toml::from_str(text).map_err(bad)?;
        if user.contains_key("vehicle_file") && user.contains_key("vehicle") {
            return Err(Error::Scenario {
                path: label.to_string(),
                problem: "both vehicle_file and a [vehicle] section: the file replaces the whole section, so the section's values would be ignored; keep one (put the values in the file, or drop vehicle_file)".into(),
            });
        }
        // Complete the user's sections from the default scenario's values at their place (a
        // serde default would take the type's default, which differs where one type serves
        // two places). If that fails, the direct parse's error names the line.
        let mut merged =
            toml::Table::try_from(Scenario::default()).map_err(|e| Error::Scenario {
                path: label.to_string(),
                problem: format!("cannot represent the default scenario: {e}"),
            })?;
        merge_onto(&mut merged, &user, "");
        toml::Value::Table(merged)
            .try_into()
            .map_err(
                |e: toml::de::Error| match toml::from_str::<Scenario>(text) {
                    Err(direct) => bad(direct),
                    Ok(_) => bad(e),
                },
            )
    }

    /// The scenario with the dotted keys set (`battery.capacity_ah`, the keys of `emsopt
    /// scenario show` and of sweeps); `label` names it in errors. Only the keys and types are
    /// checked here; [`Scenario::build`] checks the values.
    pub fn with_values(&self, label: &str, values: &[(String, toml::Value)]) -> Result<Scenario> {
        let bad = |problem: String| Error::Scenario {
            path: label.to_string(),
            problem,
        };
        let mut t = toml::Table::try_from(self)
            .map_err(|e| bad(format!("cannot represent the scenario: {e}")))?;
        for (key, v) in values {
            set_key(&mut t, key, v.clone()).map_err(bad)?;
        }
        toml::Value::Table(t)
            .try_into()
            .map_err(|e: toml::de::Error| bad(crate::bounded::clip_message(&e.to_string())))
    }

    /// Reads a scenario file.
    pub fn read(path: &Path) -> Result<Scenario> {
        let text =
            crate::bounded::read_text(path, &crate::bounded::SCENARIO, "cannot read the scenario")?;
        Scenario::parse(&path.display().to_string(), &text)
    }

    /// The scenario as TOML, every key written out.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| format!("# cannot print the scenario: {e}\n"))
    }

    /// Reads `vehicle_file` (relative to `base`) into `vehicle` and clears it; the note of
    /// [`read_vehicle`] for a peer's format.
    pub fn resolve_vehicle(&mut self, base: &Path) -> Result<Option<String>> {
        let Some(f) = self.vehicle_file.take() else {
            return Ok(None);
        };
        let (v, note) = read_vehicle(
            &base.join(&f),
            "cannot read the vehicle file (vehicle_file)",
        )?;
        self.vehicle = v;
        Ok(note)
    }

    /// The scenario with every string value that names an existing file (relative to `base`:
    /// a data file given by its path) replaced by `rename(that path)`; the rule by which the
    /// FMU packs a scenario's data files and a sweep's fingerprint hashes them.
    pub fn map_data_paths<E: From<Error>>(
        &self,
        base: &Path,
        mut rename: impl FnMut(&Path) -> std::result::Result<String, E>,
    ) -> std::result::Result<Scenario, E> {
        let bad = |e: String| Error::Scenario {
            path: self.name.clone(),
            problem: format!("cannot represent the scenario: {e}"),
        };
        let mut table = toml::Value::try_from(self).map_err(|e| bad(e.to_string()))?;
        let mut failed = None;
        for_each_string(&mut table, &mut |text| {
            let path = base.join(&*text);
            if failed.is_none() && path.is_file() {
                match rename(&path) {
                    Ok(t) => *text = t,
                    Err(e) => failed = Some(e),
                }
            }
        });
        if let Some(e) = failed {
            return Err(e);
        }
        Ok(table
            .try_into()
            .map_err(|e: toml::de::Error| bad(e.to_string()))?)
    }

    /// Resolves data references (paths relative to `base`) and builds the model.
    pub fn build(&self, label: &str, base: &Path) -> Result<Setup> {
        let mut this = self.clone();
        let vehicle_note = this.resolve_vehicle(base)?;
        let vehicle = this.vehicle.clone();
        vehicle
            .validate()
            .map_err(Error::model_in(format!("{label}: vehicle"), "vehicle"))?;
        let r = Resolver { label, base };
        let mut provenance = Vec::new();
        let p = &mut provenance;
        let cycle = take(p, r.cycle(&self.cycle, self.time_step_s)?);
        let section = |name: &'static str| move |e: Error| e.in_section(name);
        let engine = take(p, r.engine(&self.engine).map_err(section("engine"))?);
        let alternator = take(
            p,
            r.alternator(&self.alternator)
                .map_err(section("alternator"))?,
        );
        let battery = take(p, r.battery(&self.battery).map_err(section("battery"))?);
        let (aux, esc) = take(p, r.loads(&self.loads)?);

        let gb = &self.gearbox;
        let powertrain = Powertrain {
            vehicle,
            gearbox: Gearbox {
                ratios: gb.ratios.clone(),
                final_drive: gb.final_drive,
                efficiency: gb.efficiency,
            },
            shift: gb.shift.clone(),
            engine,
            alternator,
        };
        // Checked here too (the drive checks them again) so that the error names the keys.
        powertrain
            .gearbox
            .validate()
            .map_err(Error::model_in(label, "gearbox"))?;
        if cycle.gear.is_none() {
            powertrain
                .shift
                .validate(powertrain.gearbox.gears())
                .map_err(Error::model_in(label, "gearbox.shift"))?;
        }
        provenance.push(vehicle_note.unwrap_or_else(|| {
            "vehicle: ADVISOR VEH_SMCAR/WH_SMCAR figures unless overridden (or a vehicle_file)"
                .into()
        }));
        provenance.push("gearbox: ADVISOR TX_5SPD_SI ratios, constant efficiency (assumed)".into());
        if cycle.gear.is_none() {
            provenance.push(
                "gears: ASSUMED shift rule (EU 65/2012 upshift speeds with hysteresis, engine-speed and load corrections); no public gear sequence exists".into(),
            );
        }
        let mut drive = Drive::new(&powertrain, &cycle, &aux, &esc)
            .map_err(Error::model(format!("{label}: cycle '{}'", cycle.name)))?;
        drive.start_stop = take(
            &mut provenance,
            r.start_stop(&self.start_stop, self.time_step_s)?,
        );
        self.check_states_and_strategies(label, &battery, drive.len())?;
        for (name, key, v) in [
            (
                "BL1",
                "strategies.bl1.setpoint_v",
                self.strategies
                    .bl1
                    .setpoint()
                    .filter(|_| self.strategies.runs(Strategy::BL1)),
            ),
            (
                "BL2",
                "strategies.bl2.setpoint_v",
                (self.strategies.bl2.rule == emsopt_core::case1::BusRule::Setpoint
                    && self.strategies.runs(Strategy::BL2))
                .then_some(self.strategies.bl2.setpoint_v),
            ),
        ] {
            if let Some(u) = v {
                let alt = &powertrain.alternator;
                if !alt.regulator_max_v.is_finite() {
                    return Err(Error::Scenario {
                        path: label.into(),
                        problem: format!(
                            "{key} = {u} V asks {name} to hold a set point on an unregulated bus (alternator.regulated = false): set alternator.regulated = true, or rule = \"loads\""
                        ),
                    });
                }
                if !(alt.regulator_min_v..=alt.regulator_max_v).contains(&u) {
                    return Err(Error::Scenario {
                        path: label.into(),
                        problem: format!(
                            "{key} = {u} V lies outside the regulator's window [{}, {}] V (alternator.regulator_min_v, regulator_max_v): choose a set point inside it",
                            alt.regulator_min_v, alt.regulator_max_v
                        ),
                    });
                }
                provenance.push(format!(
                    "{name}: the regulator holds the battery bus at {u} V ({key}; ASSUMED set point, no public figure for this car)"
                ));
            }
        }
        if self.strategies.runs_case(Case::Dual) {
            provenance.push(format!(
                "case 2: supercapacitor {:.0} F, {:.1} mΩ (Maxwell BMOD0500 P016 datasheet), operating band {}–{} V and hard limits {}–{} V (assumed); DC/DC η {} (CO2MPAS default), conduction {} Ω (assumed), {} A max (ADVISOR)",
                self.supercap.capacitance_f,
                self.supercap.resistance_ohm * 1e3,
                self.supercap.voltage_min_v,
                self.supercap.voltage_max_v,
                self.supercap.hard_min_v,
                self.supercap.hard_max_v,
                self.dcdc.efficiency,
                self.dcdc.conduction_resistance_ohm,
                self.dcdc.current_max_a
            ));
        }
        let start = Start {
            soc_case1: self.initial.soc_case1_pct / 100.0,
            soc_case2: self.initial.soc_case2_pct / 100.0,
            u_c_v: self.initial.supercap_voltage_v,
        };
        let model = Model {
            powertrain: &powertrain,
            drive: &drive,
            battery: &battery,
            supercap: &self.supercap,
            dcdc: &self.dcdc,
            start,
        };
        let strategies = self.resolve_strategies(label, &model)?;
        Ok(Setup {
            label: label.to_string(),
            cycle,
            supercap: this.supercap.clone(),
            dcdc: this.dcdc.clone(),
            scenario: this,
            powertrain,
            battery,
            drive,
            start,
            strategies,
            provenance,
        })
    }

    /// The strategies `strategies.run` names, each the type that runs it with its settings
    /// from this scenario: the one place a strategy's name becomes its type. DP1's grids are
    /// checked against `model` here, before any strategy runs.
    fn resolve_strategies(&self, label: &str, model: &Model<'_>) -> Result<Vec<Arc<dyn Solve>>> {
        let st = &self.strategies;
        st.run
            .iter()
            .map(|s| -> Result<Arc<dyn Solve>> {
                Ok(match (s.method, s.case) {
                    (Method::Baseline, Case::Single) => Arc::new(Bl1Strategy {
                        setpoint_v: st.bl1.setpoint(),
                    }),
                    (Method::Optimal, Case::Single) => {
                        Arc::new(Opti1Strategy(self.opti1_settings()))
                    }
                    (Method::LambdaControl, Case::Single) => Arc::new(st.rt1_strategy()),
                    (Method::DynamicProgramming, Case::Single) => {
                        let dp1 = Dp1Strategy {
                            dp: st.dp,
                            dp_rate: st.dp_rate,
                            dp_polarised: st.dp_polarised,
                        };
                        dp1.validate_for(model)
                            .map_err(Error::model_in(label, "strategies"))?;
                        Arc::new(dp1)
                    }
                    (Method::Baseline, Case::Dual) => Arc::new(Bl2Strategy(st.bl2)),
                    (Method::Optimal, Case::Dual) => Arc::new(Opti2Strategy(self.opti2_settings())),
                    (Method::LambdaControl, Case::Dual) => Arc::new(st.rt2_strategy()),
                    (Method::DynamicProgramming, Case::Dual) => Arc::new(Dp2Strategy(st.dp2)),
                })
            })
            .collect()
    }

    /// The checks that need the model: the initial states within the battery's and the
    /// supercapacitor's limits, the components of case 2, the strategies' settings and
    /// sizes for a drive of `steps` steps.
    fn check_states_and_strategies(
        &self,
        label: &str,
        battery: &Battery,
        steps: usize,
    ) -> Result<()> {
        check_strategies(label, &self.strategies)?;
        let b = &self.battery;
        for (key, pct) in [
            ("soc_case1_pct", self.initial.soc_case1_pct),
            ("soc_case2_pct", self.initial.soc_case2_pct),
        ] {
            let soc0 = pct / 100.0;
            if !(soc0 >= battery.soc_min && soc0 <= battery.soc_max) {
                return Err(Error::Scenario {
                    path: label.into(),
                    problem: format!(
                        "initial.{key} = {pct}: must lie within battery.soc_min_pct..soc_max_pct ({}..{})",
                        b.soc_min_pct, b.soc_max_pct
                    ),
                });
            }
        }
        self.supercap
            .validate()
            .map_err(Error::model_in(label, "supercap"))?;
        let rate_limited = self.alternator.current_rate_limit_a_per_s.is_some();
        check_sizes(label, &self.strategies, steps, rate_limited)?;
        let dp1_rate = rate_limited && self.strategies.runs(Strategy::DP1);
        let polarised = self.battery.polarisation.enabled;
        let branches = emsopt_core::case1::dp_polarised::active_branch_count(battery);
        let dp1_polarised = polarised && !rate_limited && self.strategies.runs(Strategy::DP1);
        for (section, check) in [
            ("strategies.dp", self.strategies.dp.validate()),
            ("strategies.dp2", self.strategies.dp2.validate()),
            (
                "strategies.dp_rate",
                if dp1_rate {
                    self.strategies.dp_rate.validate_for(steps)
                } else {
                    Ok(())
                },
            ),
            (
                "strategies.dp_polarised",
                if dp1_polarised {
                    // With start-stop the table holds the engine's states.
                    let engines = emsopt_core::dp_stop::engine_states(self.start_stop.enabled);
                    self.strategies
                        .dp_polarised
                        .validate_for_engines(steps, branches, engines)
                } else {
                    Ok(())
                },
            ),
        ] {
            check.map_err(Error::model_in(label, section))?;
        }
        self.dcdc
            .validate()
            .map_err(Error::model_in(label, "dcdc"))?;
        let u0 = self.initial.supercap_voltage_v;
        if !(u0 >= self.supercap.hard_min_v && u0 <= self.supercap.hard_max_v) {
            return Err(Error::Scenario {
                path: label.into(),
                problem: format!(
                    "initial.supercap_voltage_v = {u0}: must lie within supercap.hard_min_v..hard_max_v ({}..{})",
                    self.supercap.hard_min_v, self.supercap.hard_max_v
                ),
            });
        }
        for (key, g) in [
            ("strategies.rt1", self.strategies.rt1),
            ("strategies.rt2.battery", self.strategies.rt2.battery),
            ("strategies.rt2.supercap", self.strategies.rt2.supercap),
        ] {
            check_gains(label, key, g)?;
        }
        let sc = &self.supercap;
        let rt2 = &self.strategies.rt2;
        for (key, kp, voltage_v, default_v) in [
            (
                "reserve",
                rt2.reserve.kp,
                rt2.reserve.voltage_v,
                emsopt_core::case2::Reserve::default().voltage_v,
            ),
            (
                "ceiling",
                rt2.ceiling.kp,
                rt2.ceiling.voltage_v,
                emsopt_core::case2::Ceiling::default().voltage_v,
            ),
        ] {
            let problem = if !(kp >= 0.0 && kp.is_finite()) {
                Some(format!(
                    "strategies.rt2.{key}.kp = {}: must be a finite gain ≥ 0 (0 turns the {key} off)",
                    Number(kp)
                ))
            } else if !(voltage_v > sc.hard_min_v && voltage_v <= sc.hard_max_v) {
                Some(format!(
                    "strategies.rt2.{key}.voltage_v = {}: must lie within the supercapacitor's hard limits ({}..{} V]",
                    Number(voltage_v), sc.hard_min_v, sc.hard_max_v
                ))
            } else if kp == 0.0 && voltage_v != default_v {
                Some(format!(
                    "strategies.rt2.{key}.voltage_v = {} does nothing with kp = 0 (the {key} is off by default): give strategies.rt2.{key}.kp too",
                    Number(voltage_v)
                ))
            } else {
                None
            };
            if let Some(problem) = problem {
                return Err(Error::Scenario {
                    path: label.into(),
                    problem,
                });
            }
        }
        Ok(())
    }

    /// OPTI2 settings from the scenario.
    pub fn opti2_settings(&self) -> emsopt_core::case2::opti::Opti2Settings {
        let o = &self.strategies.opti2;
        emsopt_core::case2::opti::Opti2Settings {
            grid: self.strategies.grid2,
            lambda_d: o.lambda_d,
            battery: ShootingSettings {
                initial_bracket: o.bracket_s1,
                tolerance: o.tolerance_soc_pct / 100.0,
                max_evaluations: o.max_s1_evaluations,
            },
            supercap: ShootingSettings {
                initial_bracket: o.bracket_s2,
                tolerance: o.tolerance_u_c_v,
                max_evaluations: o.max_s2_evaluations,
            },
            s1_warm_half_width: o.s1_warm_half_width,
            aim: o.aim,
        }
    }

    /// What the causal controller of `case` (RT1 or RT2) starts from: its gains and, as set
    /// points, the case's initial SOC and supercapacitor voltage. One rule for `emsopt run`,
    /// the C ABI and the FMU.
    pub fn controller_settings(&self, case: Case) -> ControllerSettings {
        let st = &self.strategies;
        ControllerSettings {
            battery: match case {
                Case::Single => st.rt1,
                Case::Dual => st.rt2.battery,
            },
            supercap: st.rt2.supercap,
            soc: match case {
                Case::Single => self.initial.soc_case1_pct,
                Case::Dual => self.initial.soc_case2_pct,
            } / 100.0,
            u_c_v: self.initial.supercap_voltage_v,
        }
    }

    /// Sets the gains a [`ControllerSettings`] holds as `case`'s (the battery loop is RT1's
    /// in case 1, RT2's battery loop in case 2).
    pub fn set_controller_gains(&mut self, case: Case, battery: PiGains, supercap: PiGains) {
        match case {
            Case::Single => self.strategies.rt1 = battery,
            Case::Dual => self.strategies.rt2.battery = battery,
        }
        self.strategies.rt2.supercap = supercap;
    }

    /// OPTI1 settings from the scenario.
    pub fn opti1_settings(&self) -> Opti1Settings {
        let o = &self.strategies.opti1;
        Opti1Settings {
            grid: self.strategies.grid,
            shooting: ShootingSettings {
                initial_bracket: o.initial_bracket,
                tolerance: o.tolerance_soc_pct / 100.0,
                max_evaluations: o.max_evaluations,
            },
            envelope_passes: o.envelope_passes,
        }
    }
}

fn lookup<'a>(
    list: &'a [Bundled],
    name: &str,
    field: &str,
    kind: &'static str,
    ext: &'static str,
) -> Result<&'a Bundled> {
    bundled::find(list, name).ok_or_else(|| Error::UnknownBundled {
        field: field.into(),
        kind,
        name: name.into(),
        known: bundled::names(list),
        ext,
    })
}

/// A load series as the drive's profile.
fn load_series(t: Vec<f64>, v: Vec<f64>, drawn: Drawn) -> LoadProfile {
    match drawn {
        Drawn::Power => LoadProfile::PowerSeries(t, v),
        Drawn::Current => LoadProfile::Series(t, v),
    }
}

/// Most candidates of the 1-D search and of DP1's control grid: 10 001 (0.015 A steps over
/// 150 A); the per-step cost grows linearly (about 15 µs a step at this bound).
pub const MAX_GRID_POINTS: usize = 10_001;
/// Most golden-section refinements of the 1-D search (60 already reach machine precision).
pub const MAX_REFINE_ITERATIONS: usize = 200;
/// Most shooting trials (each is one pass over the cycle).
pub const MAX_SHOOTING_EVALUATIONS: usize = 1_000;
/// Largest DP cost-to-go table, bytes (4 GiB).
pub const MAX_DP_TABLE_BYTES: f64 = 4.0 * (1u64 << 30) as f64;
/// Most DP stage evaluations (about 15 ns each on one core: 1e11 is about 25 min).
pub const MAX_DP_EVALUATIONS: f64 = 1e11;
/// Largest search cache (per step and candidate, 8 B), bytes (1 GiB).
pub const MAX_CACHE_BYTES: f64 = (1u64 << 30) as f64;

/// Every size a user can set, checked against its bound before anything is allocated; the
/// error names the key, the value, the bound and what the value would cost.
pub(crate) fn check_sizes(
    label: &str,
    st: &StrategiesSection,
    steps: usize,
    rate_limited: bool,
) -> Result<()> {
    let err = |problem: String| {
        Err(Error::Scenario {
            path: label.into(),
            problem,
        })
    };
    let n = steps as f64;
    let range = |key: &str, v: usize, lo: usize, hi: usize, what: &str| -> Result<()> {
        if v < lo || v > hi {
            return err(format!("{key} = {v}: must lie within {lo}..={hi} ({what})"));
        }
        Ok(())
    };
    let g = st.grid.points;
    range(
        "strategies.grid.points",
        g,
        2,
        MAX_GRID_POINTS,
        "candidate currents per step, both bounds included",
    )?;
    range(
        "strategies.dp.control_points",
        st.dp.control_points,
        2,
        MAX_GRID_POINTS,
        "candidate currents per step",
    )?;
    let dp1_cache = st.runs(Strategy::DP1) && !rate_limited;
    for (key, points) in [
        ("strategies.grid.points", g),
        (
            "strategies.dp.control_points",
            if dp1_cache { st.dp.control_points } else { 0 },
        ),
    ] {
        let cache = n * points as f64 * 8.0;
        if cache > MAX_CACHE_BYTES {
            return err(format!(
                "{key} = {points}: its search cache would take {:.2} GiB for {steps} steps (at most 1 GiB); use fewer points or a coarser time_step_s",
                cache / (1u64 << 30) as f64
            ));
        }
    }
    range(
        "strategies.grid.refine_iterations",
        st.grid.refine_iterations,
        0,
        MAX_REFINE_ITERATIONS,
        "60 reach machine precision",
    )?;
    for (key, v) in [
        ("strategies.grid2.alt_points", st.grid2.alt_points),
        ("strategies.grid2.dc_points", st.grid2.dc_points),
    ] {
        range(
            key,
            v,
            2,
            emsopt_core::minimiser::MAX_AXIS_POINTS,
            "the 2-D search's per-step tables live on the stack",
        )?;
    }
    for (key, v) in [
        ("strategies.opti1.max_evaluations", st.opti1.max_evaluations),
        (
            "strategies.opti2.max_s1_evaluations",
            st.opti2.max_s1_evaluations,
        ),
        (
            "strategies.opti2.max_s2_evaluations",
            st.opti2.max_s2_evaluations,
        ),
    ] {
        range(
            key,
            v,
            1,
            MAX_SHOOTING_EVALUATIONS,
            "each trial is a pass over the cycle",
        )?;
    }
    range(
        "strategies.opti1.envelope_passes",
        st.opti1.envelope_passes,
        0,
        MAX_SHOOTING_EVALUATIONS,
        "each is a pass over the cycle",
    )?;
    let dp = &st.dp;
    range(
        "strategies.dp.soc_points",
        dp.soc_points,
        3,
        usize::MAX,
        "SOC grid points",
    )?;
    let d2 = &st.dp2;
    for (key, v, lo) in [
        ("strategies.dp2.soc_points", d2.soc_points, 3),
        ("strategies.dp2.u_c_points", d2.u_c_points, 3),
        ("strategies.dp2.alt_points", d2.alt_points, 2),
        ("strategies.dp2.dc_points", d2.dc_points, 2),
    ] {
        range(key, v, lo, usize::MAX, "grid points")?;
    }
    let gib = |b: f64| b / (1u64 << 30) as f64;
    // What a DP costs is checked when it runs (a long trip without DP must not be refused
    // for the DP grids); under a rate limit DP1 runs over SOC × current ([strategies.dp_rate],
    // checked by its own settings).
    for (keys, states, controls, active) in [
        (
            "strategies.dp.soc_points × control_points",
            dp.soc_points as f64,
            dp.control_points as f64,
            st.runs(Strategy::DP1) && !rate_limited,
        ),
        (
            "strategies.dp2.soc_points × u_c_points × alt_points × dc_points",
            (d2.soc_points * d2.u_c_points) as f64,
            (d2.alt_points * d2.dc_points) as f64,
            st.runs(Strategy::DP2),
        ),
    ] {
        if !active {
            continue;
        }
        let bytes = (n + 1.0) * states * 8.0;
        let evaluations = n * states * controls;
        if bytes > MAX_DP_TABLE_BYTES {
            return err(format!(
                "{keys}: the cost-to-go table would take {:.1} GiB for {steps} steps (at most {:.0} GiB); use a coarser grid",
                gib(bytes),
                gib(MAX_DP_TABLE_BYTES)
            ));
        }
        if evaluations > MAX_DP_EVALUATIONS {
            return err(format!(
                "{keys}: {evaluations:.2e} stage evaluations for {steps} steps, about {:.0} min (at most {MAX_DP_EVALUATIONS:.0e}, about 25 min); use a coarser grid",
                evaluations * 15e-9 / 60.0
            ));
        }
    }
    Ok(())
}

/// Deep-merges `user` onto `base` (tables recursively, every other value replaced); a
/// user value for one of a set of [`ALTERNATIVE_KEYS`] removes the base's other choices.
fn merge_onto(base: &mut toml::Table, user: &toml::Table, prefix: &str) {
    for (k, v) in user {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match (base.get_mut(k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(u)) => merge_onto(b, u, &key),
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
        for name in rivals(&key) {
            if !user.contains_key(name) {
                base.remove(name);
            }
        }
    }
}

/// A λ-control loop's gains are meaningful only with s0 > 0 (electricity has a positive
/// price) and K_p, K_i ≥ 0 (a negative gain drives the state away from its set point).
/// The list of strategies and the shooting settings, checked before any solve: a list that
/// names at least one strategy, each once; brackets `lo < hi`, finite; tolerances > 0.
fn check_strategies(label: &str, st: &StrategiesSection) -> Result<()> {
    let err = |problem: String| {
        Err(Error::Scenario {
            path: label.into(),
            problem,
        })
    };
    if st.run.is_empty() {
        return err(
            "strategies.run = []: name at least one strategy, e.g. [\"BL1\", \"OPTI1\", \"RT1\"] (they are BL1, OPTI1, RT1, DP1, BL2, OPTI2, RT2, DP2)".into(),
        );
    }
    for (i, s) in st.run.iter().enumerate() {
        if st.run[..i].contains(s) {
            return err(format!(
                "strategies.run names {} twice: name each strategy once",
                s.name()
            ));
        }
    }
    for (key, v) in [
        ("strategies.bl1.setpoint_v", st.bl1.setpoint_v),
        ("strategies.bl2.setpoint_v", st.bl2.setpoint_v),
    ] {
        if !(10.0..=16.0).contains(&v) {
            let u = v;
            return err(format!(
                "{key} = {}: must be a bus voltage within 10..=16 V (a 14 V net's regulator set point, e.g. 14.3)",
                Number(u)
            ));
        }
    }
    let o1 = &st.opti1;
    let o2 = &st.opti2;
    for (key, [lo, hi]) in [
        ("strategies.opti1.initial_bracket", o1.initial_bracket),
        ("strategies.opti2.bracket_s1", o2.bracket_s1),
        ("strategies.opti2.bracket_s2", o2.bracket_s2),
    ] {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return err(format!(
                "{key} = [{}, {}]: must be two finite equivalence factors, the lower first (e.g. [2.0, 4.0])",
                Number(lo),
                Number(hi)
            ));
        }
    }
    for (key, v, what) in [
        (
            "strategies.opti1.tolerance_soc_pct",
            o1.tolerance_soc_pct,
            "% SOC, e.g. 0.01",
        ),
        (
            "strategies.opti2.tolerance_soc_pct",
            o2.tolerance_soc_pct,
            "% SOC, e.g. 0.01",
        ),
        (
            "strategies.opti2.tolerance_u_c_v",
            o2.tolerance_u_c_v,
            "V, e.g. 0.01",
        ),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return err(format!(
                "{key} = {}: must be a finite tolerance > 0, {what}",
                Number(v)
            ));
        }
    }
    for (key, v) in [
        ("strategies.opti2.lambda_d", o2.lambda_d),
        ("strategies.opti2.s1_warm_half_width", o2.s1_warm_half_width),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return err(format!("{key} = {}: must be finite and ≥ 0", Number(v)));
        }
    }
    Ok(())
}

fn check_gains(label: &str, key: &str, g: PiGains) -> Result<()> {
    for (name, v, ok, rule) in [
        ("s0", g.s0, g.s0 > 0.0, "> 0"),
        ("kp", g.kp, g.kp >= 0.0, "≥ 0"),
        ("ki", g.ki, g.ki >= 0.0, "≥ 0"),
    ] {
        if !(ok && v.is_finite()) {
            return Err(Error::Scenario {
                path: label.into(),
                problem: format!("{key}.{name} = {v}: must be finite and {rule}"),
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A model error names the scenario key in full: the core names the field, the
    /// resolver of its section adds the section.
    #[test]
    fn a_bad_figure_is_named_by_its_full_key() {
        type Spoil = fn(&mut Scenario);
        let cases: [(&str, Spoil); 10] = [
            ("alternator.pulley_ratio", |s| {
                s.alternator.pulley_ratio = -1.0
            }),
            ("alternator.claw_pole.diode_drop_v", |s| {
                s.alternator.claw_pole.diode_drop_v = -1.0
            }),
            ("vehicle.mass_kg", |s| s.vehicle.mass_kg = -1.0),
            ("gearbox.final_drive", |s| s.gearbox.final_drive = 0.0),
            ("gearbox.shift.hysteresis_kmh", |s| {
                s.gearbox.shift.hysteresis_kmh = -1.0
            }),
            ("loads.esc.generator.power_w", |s| {
                s.loads.esc.generator.power_w = -1.0
            }),
            ("battery.coulombic_efficiency", |s| {
                s.battery.coulombic_efficiency = Some(1.5)
            }),
            ("supercap.capacitance_f", |s| {
                s.supercap.capacitance_f = -1.0
            }),
            ("dcdc.efficiency", |s| s.dcdc.efficiency = 2.0),
            ("strategies.dp.band_pct", |s| {
                s.strategies.dp.band_pct = -1.0
            }),
        ];
        for (key, spoil) in cases {
            let mut s = Scenario::default();
            spoil(&mut s);
            let e = s.build("s.toml", Path::new(".")).unwrap_err().to_string();
            assert!(e.contains(&format!("'{key}'")), "{key}: {e}");
        }
        // The engine's keys are in rpm, MJ/kg and kg/L: named so, with the value as given.
        let mut s = Scenario::default();
        s.engine.idle_speed_rpm = -800.0;
        let e = s.build("s.toml", Path::new(".")).unwrap_err().to_string();
        assert!(e.contains("engine.idle_speed_rpm = -800"), "{e}");
        s.engine.idle_speed_rpm = 90_000.0;
        let e = s.build("s.toml", Path::new(".")).unwrap_err().to_string();
        assert!(e.contains("'engine.idle_speed_radps'"), "{e}");
    }

    #[test]
    fn default_round_trips_and_builds() {
        let s = Scenario::default();
        let text = s.to_toml();
        let back = Scenario::parse("x", &text).unwrap();
        assert_eq!(back, s);
        let setup = s.build("default", Path::new(".")).unwrap();
        assert_eq!(setup.drive.len(), 1081);
    }

    #[test]
    fn the_shipped_scenario_file_is_the_default() {
        // The repository's copy (not part of this crate's package).
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper_artemis_rural.toml");
        let text = std::fs::read_to_string(path).unwrap();
        assert_eq!(
            Scenario::parse("paper_artemis_rural.toml", &text).unwrap(),
            Scenario::default()
        );
        // And written out in full, as `emsopt scenario show` prints it (a new key is added
        // to the file too): the text below its leading comment.
        let body: String = text
            .lines()
            .skip_while(|l| l.starts_with('#') || l.is_empty())
            .map(|l| format!("{l}\n"))
            .collect();
        assert_eq!(body, Scenario::default().to_toml());
    }

    #[test]
    fn unknown_key_is_named() {
        let e = Scenario::parse("s.toml", "[battery]\ncapacity_ahh = 3\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("s.toml") && e.contains("capacity_ahh") && e.contains("line 2"),
            "{e}"
        );
    }

    #[test]
    fn partial_file_takes_defaults() {
        let s = Scenario::parse("s.toml", "[battery]\ncapacity_ah = 90\n").unwrap();
        assert_eq!(s.battery.capacity_ah, Some(90.0));
        assert_eq!(s.battery.source, "PB25");
        assert_eq!(s.engine, EngineSection::default());
    }

    #[test]
    fn unknown_bundled_lists_known() {
        let s = Scenario {
            cycle: CycleSection {
                source: "artemis_rurall".into(),
                ..Default::default()
            },
            ..Default::default()
        };
        let e = s.build("s", Path::new(".")).unwrap_err().to_string();
        assert!(
            e.contains("artemis_rural_road") && e.contains("artemis_rurall"),
            "{e}"
        );
    }

    #[test]
    fn meaningless_gains_and_reserves_are_named() {
        for (text, needle) in [
            (
                "[strategies.rt1]\ns0 = -3.0\nkp = 1.0\nki = 0.0\n",
                "strategies.rt1.s0 = -3",
            ),
            (
                "[strategies.rt2.supercap]\ns0 = 2.0\nkp = -5.0\nki = 0.0\n",
                "strategies.rt2.supercap.kp = -5",
            ),
            (
                "[strategies.rt2.reserve]\nvoltage_v = 20.0\n",
                "strategies.rt2.reserve.voltage_v = 20",
            ),
            (
                "[strategies.rt2.reserve]\nkp = -1.0\n",
                "strategies.rt2.reserve.kp = -1",
            ),
            (
                "[alternator]\ncurrent_rate_limit_a_per_s = 10.0\n[strategies]\nrun = [\"DP1\"]\n[strategies.dp_rate]\nsoc_points = 100000\ncurrent_points = 1000\n",
                "GiB",
            ),
            (
                "[strategies]\nrun = [\"DP1\"]\n[strategies.dp_polarised]\nsoc_points = 2001\npolarisation_points = 101\n",
                "GiB",
            ),
            (
                "[strategies]\nrun = [\"DP1\"]\n[strategies.dp_polarised]\nsoc_points = 2001\ncontrol_points = 2001\n",
                "evaluations of the plant",
            ),
        ] {
            let s = Scenario::parse("s.toml", text).unwrap();
            let e = s.build("s.toml", Path::new(".")).unwrap_err().to_string();
            assert!(e.contains(needle) && e.contains("s.toml"), "{e}");
        }
    }

    #[test]
    fn start_stop_sizes_dp1_with_the_engine_states() {
        let on = "[start_stop]\nenabled = true\n";
        // DP1's table with start-stop holds three engine states: a grid that fits without
        // them may not with them, and the error says so.
        let grid = "[strategies.dp_polarised]\nsoc_points = 2001\npolarisation_points = 11\ncontrol_points = 2\n";
        let run = "[strategies]\nrun = [\"DP1\"]\n";
        let without = Scenario::parse("s.toml", &format!("{run}{grid}")).unwrap();
        let with = Scenario::parse("s.toml", &format!("{on}{run}{grid}")).unwrap();
        let bytes = |s: &Scenario| {
            s.build("s.toml", Path::new("."))
                .err()
                .map(|e| e.to_string())
        };
        match (bytes(&without), bytes(&with)) {
            (None, Some(e)) => assert!(e.contains("3 engine state(s)"), "{e}"),
            other => panic!("the grid should fit without start-stop only: {other:?}"),
        }
    }

    #[test]
    fn any_single_key_of_any_section_may_be_given_alone() {
        // For every leaf of the default scenario: a file with only that key (at its default
        // value) is the default scenario. Covers a partial section of every kind.
        fn leaves(
            t: &toml::Table,
            prefix: &mut Vec<String>,
            out: &mut Vec<(Vec<String>, toml::Value)>,
        ) {
            for (k, v) in t {
                prefix.push(k.clone());
                match v {
                    toml::Value::Table(sub) => leaves(sub, prefix, out),
                    _ => out.push((prefix.clone(), v.clone())),
                }
                prefix.pop();
            }
        }
        let default = Scenario::default();
        let table = toml::Table::try_from(&default).unwrap();
        let mut all = Vec::new();
        leaves(&table, &mut Vec::new(), &mut all);
        assert!(all.len() > 100, "{} leaves", all.len());
        for (path, v) in all {
            let mut t = toml::Table::new();
            let mut cur = &mut t;
            for p in &path[..path.len() - 1] {
                cur = cur
                    .entry(p.clone())
                    .or_insert(toml::Value::Table(Default::default()))
                    .as_table_mut()
                    .unwrap();
            }
            cur.insert(path[path.len() - 1].clone(), v);
            let text = toml::to_string(&t).unwrap();
            let s = Scenario::parse("one.toml", &text)
                .unwrap_or_else(|e| panic!("{}: {e}\n{text}", path.join(".")));
            assert_eq!(s, default, "{}", path.join("."));
        }
        // A partial section takes the default of its own place, not a type-wide one.
        let s = Scenario::parse("p.toml", "[strategies.rt2.supercap]\nkp = 7.0\n").unwrap();
        assert_eq!(s.strategies.rt2.supercap.kp, 7.0);
        assert_eq!(
            s.strategies.rt2.supercap.s0,
            default.strategies.rt2.supercap.s0
        );
        assert_eq!(s.strategies.rt2.battery, default.strategies.rt2.battery);
        // Another of a set of alternatives replaces the default's choice.
        let s = Scenario::parse(
            "a.toml",
            "[loads.aux]\ncurrent_a = 50.0\n[strategies.rt1]\nkp = 1.0\n",
        )
        .unwrap();
        assert_eq!(
            (s.loads.aux.current_a, s.loads.aux.power_w),
            (Some(50.0), None)
        );
        // And an unknown key is still named with its line.
        let e = Scenario::parse("u.toml", "[strategies.rt1]\nkp = 1.0\nkpp = 2.0\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("kpp") && e.contains("line 3"), "{e}");
    }

    #[test]
    fn vehicle_file_and_a_vehicle_section_are_not_both_taken() {
        let e = Scenario::parse(
            "v.toml",
            "vehicle_file = \"car.toml\"\n[vehicle]\nmass_kg = 1200.0\n",
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("vehicle_file") && e.contains("[vehicle]") && e.contains("v.toml"),
            "{e}"
        );
    }

    #[test]
    fn every_search_cache_is_bounded_for_long_trips() {
        // A million-step trip with the default strategies (no DP) is allowed.
        let mut st = StrategiesSection::default();
        assert!(check_sizes("s", &st, 1_000_000, false).is_ok());
        // DP1 on it is refused for its table, and a fine DP1 control grid for its cache.
        st.run.push(Strategy::DP1);
        let e = check_sizes("s", &st, 1_000_000, false)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("soc_points × control_points") && e.contains("GiB"),
            "{e}"
        );
        st.dp.soc_points = 3;
        st.dp.control_points = 10_001;
        let e = check_sizes("s", &st, 1_000_000, false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("strategies.dp.control_points = 10001"), "{e}");
        // Under a rate limit DP1 runs over SOC × current instead: its own bound applies.
        assert!(check_sizes("s", &st, 1_000_000, true).is_ok());
        st.run.pop();
        st.grid.points = 10_001;
        let e = check_sizes("s", &st, 1_000_000, false)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("strategies.grid.points = 10001") && e.contains("GiB"),
            "{e}"
        );
    }
}
