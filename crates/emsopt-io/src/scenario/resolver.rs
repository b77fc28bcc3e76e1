//! One resolver per section: [`Resolver`] turns a section into its model part and the
//! provenance lines that say where each figure came from.

use super::{
    read_cycle_with, AlternatorSection, BatterySection, ChargeAcceptance, CycleSection, DataRef,
    EngineSection, LoadsSection, OverrunPolicy, PolarisationSection, StartStopSection,
    DEFAULT_AUX_POWER_W,
};
use crate::bundled::{self, Bundled};
use crate::csvio::CsvFile;
use crate::error::{Error, Result};
use crate::readers::{self, BatteryEdge, EngineSpecEdge};
use emsopt_core::alternator::Alternator;
use emsopt_core::battery::Battery;
use emsopt_core::cycle::Cycle;
use emsopt_core::drive::LoadProfile;
use emsopt_core::engine::{Engine, FuelCutRule, Overrun, ZeroFuelTorque};
use emsopt_core::error::Number;
use emsopt_core::loads::Drawn;
use std::path::{Path, PathBuf};

/// A resolver's part, its provenance lines added to `provenance`.
pub(super) fn take<T>(provenance: &mut Vec<String>, (part, lines): (T, Vec<String>)) -> T {
    provenance.extend(lines);
    part
}

/// Resolves a scenario's sections into model parts: each resolver reads its section (and
/// the files it names, relative to `base`) and returns the part with its provenance lines.
pub(super) struct Resolver<'a> {
    /// Where the scenario came from, for errors.
    pub(super) label: &'a str,
    /// The folder its paths are relative to.
    pub(super) base: &'a Path,
}

impl Resolver<'_> {
    /// `[start_stop]` at `time_step_s`: the system's figures in SI, `None` when off.
    pub(super) fn start_stop(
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
    pub(super) fn path(&self, p: &str) -> PathBuf {
        self.base.join(p)
    }

    /// `[cycle]` at `time_step_s`: the cycle read, resampled when the step is not its own.
    pub(super) fn cycle(
        &self,
        section: &CycleSection,
        time_step_s: f64,
    ) -> Result<(Cycle, Vec<String>)> {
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
    pub(super) fn engine(&self, section: &EngineSection) -> Result<(Engine, Vec<String>)> {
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
    pub(super) fn alternator(
        &self,
        section: &AlternatorSection,
    ) -> Result<(Alternator, Vec<String>)> {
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
                    .validate()
                    .and_then(|()| a.claw_pole.model().build(a.pulley_ratio))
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
    pub(super) fn battery(&self, section: &BatterySection) -> Result<(Battery, Vec<String>)> {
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
    pub(super) fn polarisation(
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
    pub(super) fn loads(
        &self,
        section: &LoadsSection,
    ) -> Result<((LoadProfile, LoadProfile), Vec<String>)> {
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
                LoadProfile::Generator(g.generator())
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

/// The provenance line of an engine's zero-fuel torque and overrun policy.
pub(super) fn zero_fuel_provenance(engine: &Engine) -> String {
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

pub(super) fn lookup<'a>(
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
pub(super) fn load_series(t: Vec<f64>, v: Vec<f64>, drawn: Drawn) -> LoadProfile {
    match drawn {
        Drawn::Power => LoadProfile::PowerSeries(t, v),
        Drawn::Current => LoadProfile::Series(t, v),
    }
}
