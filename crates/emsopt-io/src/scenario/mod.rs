//! The scenario file (TOML): every part of a study as data. Any key left out takes the
//! default of the paper's setting on the Artemis Rural Road ([`Scenario::default`], printed
//! in full by `emsopt scenario show`); unknown keys are errors. Parts that name data take
//! a bundled name, or a path (relative to the scenario file) ending in `.csv`.

use crate::error::{Error, Result};
use emsopt_core::battery::Battery;
use emsopt_core::case1::bl1::Bl1Strategy;
use emsopt_core::case1::dp::Dp1Strategy;
use emsopt_core::case1::opti::{Opti1Settings, Opti1Strategy};
use emsopt_core::case1::rt1::Rt1Strategy;
use emsopt_core::case2::bl2::Bl2Strategy;
use emsopt_core::case2::dp::Dp2Strategy;
use emsopt_core::case2::opti::Opti2Strategy;
use emsopt_core::case2::rt2::Rt2Strategy;
use emsopt_core::cycle::Cycle;
use emsopt_core::drive::{Drive, Powertrain};
use emsopt_core::error::Number;
use emsopt_core::gearbox::Gearbox;
use emsopt_core::lambda_control::PiGains;
use emsopt_core::shooting::ShootingSettings;
use emsopt_core::strategy::{Case, Method, Strategy};
use emsopt_core::study::{Model, Solve, Start};
use emsopt_core::supercap::{Dcdc, Supercap, Validate};
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::Arc;

mod checks;
mod data;
mod resolver;
mod sections;

pub(crate) use checks::check_sizes;
use checks::{check_gains, check_strategies};
pub use checks::{
    MAX_CACHE_BYTES, MAX_DP_EVALUATIONS, MAX_DP_TABLE_BYTES, MAX_GRID_POINTS,
    MAX_REFINE_ITERATIONS, MAX_SHOOTING_EVALUATIONS,
};
pub use data::*;
use resolver::{lookup, take, Resolver};
pub use sections::*;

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
    pub vehicle: VehicleSection,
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
            vehicle: VehicleSection::default(),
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
        let vehicle = this
            .vehicle
            .vehicle()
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
            shift: gb.shift.rule(),
            engine,
            alternator,
        };
        // Checked here too (the drive checks them again) so that the error names the keys.
        powertrain
            .gearbox
            .validate()
            .map_err(Error::model_in(label, "gearbox"))?;
        if cycle.gear.is_none() {
            gb.shift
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
                            dp: st.dp.settings(),
                            dp_rate: st.dp_rate.settings(),
                            dp_polarised: st.dp_polarised.settings(),
                        };
                        dp1.validate_for(model)
                            .map_err(Error::model_in(label, "strategies"))?;
                        Arc::new(dp1)
                    }
                    (Method::Baseline, Case::Dual) => Arc::new(Bl2Strategy(st.bl2)),
                    (Method::Optimal, Case::Dual) => Arc::new(Opti2Strategy(self.opti2_settings())),
                    (Method::LambdaControl, Case::Dual) => Arc::new(st.rt2_strategy()),
                    (Method::DynamicProgramming, Case::Dual) => {
                        Arc::new(Dp2Strategy(st.dp2.settings()))
                    }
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
        // Checked in the scenario's units first: the settings check their SI fields again.
        let st = &self.strategies;
        for (section, band_pct, end_tolerance_pct) in [
            ("dp", st.dp.band_pct, st.dp.end_tolerance_pct),
            ("dp2", st.dp2.band_pct, st.dp2.end_tolerance_pct),
            ("dp_rate", st.dp_rate.band_pct, st.dp_rate.end_tolerance_pct),
            (
                "dp_polarised",
                st.dp_polarised.band_pct,
                st.dp_polarised.end_tolerance_pct,
            ),
        ] {
            for (key, v) in [
                ("band_pct", band_pct),
                ("end_tolerance_pct", end_tolerance_pct),
            ] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(Error::Scenario {
                        path: label.into(),
                        problem: format!(
                            "strategies.{section}.{key} = {v}: must be a positive number, % SOC"
                        ),
                    });
                }
            }
        }
        for (section, check) in [
            ("strategies.dp", st.dp.settings().validate()),
            ("strategies.dp2", st.dp2.settings().validate()),
            (
                "strategies.dp_rate",
                if dp1_rate {
                    st.dp_rate.settings().validate_for(steps)
                } else {
                    Ok(())
                },
            ),
            (
                "strategies.dp_polarised",
                if dp1_polarised {
                    // With start-stop the table holds the engine's states.
                    let engines = emsopt_core::dp_stop::engine_states(self.start_stop.enabled);
                    st.dp_polarised
                        .settings()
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
            ("alternator.claw_pole.cut_in_speed_rpm", |s| {
                s.alternator.claw_pole.cut_in_speed_rpm = -1.0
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
        ];
        for (key, spoil) in cases {
            let mut s = Scenario::default();
            spoil(&mut s);
            let e = s.build("s.toml", Path::new(".")).unwrap_err().to_string();
            assert!(e.contains(&format!("'{key}'")), "{key}: {e}");
        }
        // The keys in % SOC: named so, with the value as given, before the settings in SI.
        for (key, spoil) in [
            (
                "'battery.soc_min_pct / soc_max_pct' = 96",
                (|s| s.battery.soc_min_pct = 96.0) as Spoil,
            ),
            ("'battery.soc_min_pct / soc_max_pct' = 40", |s| {
                s.battery.soc_max_pct = 100.5
            }),
            (
                "strategies.dp.band_pct = -1",
                (|s| s.strategies.dp.band_pct = -1.0) as Spoil,
            ),
            ("strategies.dp2.end_tolerance_pct = 0", |s| {
                s.strategies.dp2.end_tolerance_pct = 0.0
            }),
            ("strategies.dp_rate.band_pct = NaN", |s| {
                s.strategies.dp_rate.band_pct = f64::NAN
            }),
            ("strategies.dp_polarised.end_tolerance_pct = -0.5", |s| {
                s.strategies.dp_polarised.end_tolerance_pct = -0.5
            }),
        ] {
            let mut s = Scenario::default();
            spoil(&mut s);
            let e = s.build("s.toml", Path::new(".")).unwrap_err().to_string();
            assert!(e.contains(key), "{key}: {e}");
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

    /// The sections in the scenario's units convert to core's SI defaults exactly.
    #[test]
    fn sections_in_edge_units_are_core_defaults_in_si() {
        use emsopt_core::gearbox::ShiftRule;
        use emsopt_core::loads::EscGenerator;
        assert_eq!(ShiftSection::default().rule(), ShiftRule::eu_65_2012());
        assert_eq!(
            VehicleSection::default().vehicle().unwrap(),
            emsopt_core::vehicle::Vehicle::advisor_small_car()
        );
        // Coast-down coefficients per km/h become per m/s: f1·3.6, f2·3.6².
        let coast = VehicleSection {
            drag_coefficient: None,
            frontal_area_m2: None,
            rolling_resistance: None,
            f0_n: Some(120.0),
            f1_n_per_kmh: Some(0.5),
            f2_n_per_kmh2: Some(0.03),
            ..VehicleSection::default()
        };
        let v = coast.vehicle().unwrap();
        assert_eq!(
            v.resistance,
            emsopt_core::vehicle::Resistance::CoastDown {
                f0_n: 120.0,
                f1_n_per_mps: 0.5 * 3.6,
                f2_n_per_mps2: 0.03 * (3.6 * 3.6),
            }
        );
        let back = VehicleSection::from(&v);
        for (a, b) in [
            (back.f1_n_per_kmh, coast.f1_n_per_kmh),
            (back.f2_n_per_kmh2, coast.f2_n_per_kmh2),
        ] {
            let (a, b) = (a.unwrap(), b.unwrap());
            assert!((a - b).abs() <= 4.0 * f64::EPSILON * b, "{a} vs {b}");
        }
        assert_eq!(
            ClawPoleSection::default().model(),
            emsopt_core::alternator::ClawPoleModel::default()
        );
        assert_eq!(
            EscGeneratorSection::default().generator(),
            EscGenerator::default()
        );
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
