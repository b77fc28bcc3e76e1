//! The cycle pushed through vehicle, gearbox and clutch: everything the energy management
//! cannot change, computed once per cycle (spec section 1).
//!
//! For every step this fixes the engine and alternator speeds, the torque the primary
//! shaft needs `T_ps`, the engine's torque limits, whether fuel may be cut, the
//! alternator's current limit and the loads, and it precomputes the fuel map cut at the
//! engine speed and the alternator map cut at the alternator speed, so that the per-step
//! search interpolates in one dimension only.

use crate::alternator::{Alternator, RPM};
use crate::cycle::Cycle;
use crate::engine::Engine;
use crate::error::{Error, Result};
use crate::gearbox::{Gearbox, ShiftRule};
use crate::loads::EscGenerator;
use crate::table::Axis;
use crate::vehicle::{wheel_steps, Vehicle};
pub use emsopt_controller::powertrain::PowertrainRef;
pub use emsopt_controller::start_stop::{Standstill, StartStop};
pub use emsopt_controller::step::{Clutch, DriveStep, Measured, StepView};
use emsopt_controller::table::Cut;

/// Where a load comes from, and how it draws: a current (A) whatever the bus voltage, or
/// a power (W) drawn at the bus voltage (spec section 2).
#[derive(Clone, Debug, PartialEq)]
pub enum LoadProfile {
    /// A constant current, A.
    Constant(f64),
    /// A constant power, W.
    ConstantPower(f64),
    /// A current time series (time s, current A), held from each sample to the next.
    Series(Vec<f64>, Vec<f64>),
    /// A power time series (time s, power W), held from each sample to the next.
    PowerSeries(Vec<f64>, Vec<f64>),
    /// The assumed eSC generator (only for the eSC).
    Generator(EscGenerator),
}

impl LoadProfile {
    /// The load at time `t`: its current part (A) and its power part (W).
    fn at(&self, t: f64) -> (f64, f64) {
        let held = |ts: &[f64], vs: &[f64]| vs[ts.partition_point(|&x| x <= t).saturating_sub(1)];
        match self {
            LoadProfile::Constant(i) => (*i, 0.0),
            LoadProfile::ConstantPower(p) => (0.0, *p),
            LoadProfile::Series(ts, is) => (held(ts, is), 0.0),
            LoadProfile::PowerSeries(ts, ps) => (0.0, held(ts, ps)),
            LoadProfile::Generator(_) => (0.0, 0.0),
        }
    }
}

/// The components that turn a cycle into a drive.
#[derive(Clone, Debug, PartialEq)]
pub struct Powertrain {
    /// Body and wheels.
    pub vehicle: Vehicle,
    /// Gearbox.
    pub gearbox: Gearbox,
    /// Shift rule for cycles without a gear column.
    pub shift: ShiftRule,
    /// Engine.
    pub engine: Engine,
    /// Alternator.
    pub alternator: Alternator,
}

impl Powertrain {
    /// The tables and figures a step needs, borrowed: the controller crate's view, which
    /// completes steps and cuts the maps for drives built from cycles and measured alike.
    pub fn as_ref(&self) -> PowertrainRef<'_> {
        PowertrainRef {
            fuel: self.engine.fuel.as_ref(),
            max_torque: self.engine.max_torque.as_ref(),
            min_torque: self.engine.min_torque.as_ref(),
            fuel_cut_speed: self.engine.fuel_cut_speed,
            fuel_cut_rule: self.engine.fuel_cut_rule,
            lhv_j_per_kg: self.engine.lhv_j_per_kg,
            alt_efficiency: self.alternator.efficiency.as_ref(),
            alt_max_current: self.alternator.max_current.as_ref(),
            alt_drag: self.alternator.drag.as_ref(),
            alt_map_voltage_v: self.alternator.map_voltage_v,
            alt_rate_limit_a_per_s: self.alternator.rate_limit_a_per_s,
            pulley_ratio: self.alternator.pulley_ratio,
            ratios: &self.gearbox.ratios,
            final_drive: self.gearbox.final_drive,
            gearbox_efficiency: self.gearbox.efficiency,
            wheel_radius_m: self.vehicle.wheel_radius_m,
        }
    }
}

/// A cycle pushed through a powertrain, with the loads.
#[derive(Clone, Debug, PartialEq)]
pub struct Drive {
    /// Cycle name.
    pub cycle_name: String,
    /// One entry per step.
    pub steps: Vec<DriveStep>,
    /// Initial and final vehicle speed, m/s (for the kinetic-energy check).
    pub speed_ends_mps: (f64, f64),
    /// Whether the gears came from the shift rule.
    pub gears_from_rule: bool,
    fuel_axis: Axis,
    fuel_cuts: Vec<f64>,
    /// The cost map's cuts on the fuel axis, when a pollutant is priced.
    cost_cuts: Option<Vec<f64>>,
    /// The HC, CO and NOx maps' cuts, `[step][pollutant][torque node]`, when the engine has them.
    emission_cuts: Option<Vec<f64>>,
    eta_axis: Axis,
    eta_cuts: Vec<f64>,
    /// Q_lhv, J/kg.
    pub lhv_j_per_kg: f64,
    /// Pulley ratio ρ.
    pub pulley_ratio: f64,
    /// The output voltage at which the alternator map holds, V.
    pub alt_map_voltage_v: f64,
    /// The regulator's highest bus voltage, V (+∞: an unregulated bus).
    pub bus_max_v: f64,
    /// The regulator's lowest bus voltage, V (−∞: no lower edge).
    pub bus_min_v: f64,
    /// The start-stop system, when the car has one switched on (`None`: the engine idles
    /// at every standstill).
    pub start_stop: Option<StartStop>,
    /// Each step's place in its standstill, `None` while moving ([`standstills`]).
    stands: Vec<Option<Standstill>>,
}

/// Whether the car stands at step `s`: zero speed with the clutch open.
#[inline]
pub fn is_standing(s: &DriveStep) -> bool {
    s.speed_mps == 0.0 && s.clutch == Clutch::Open
}

/// Each step's place in its standstill: a standstill is a run of steps at zero speed with
/// the clutch open ([`is_standing`]); its last step launches unless the cycle ends standing.
/// The time left is the cycle's own (an offline strategy may read it; a causal one does not).
pub fn standstills(steps: &[DriveStep]) -> Vec<Option<Standstill>> {
    let mut out = vec![None; steps.len()];
    let mut k = 0;
    while k < steps.len() {
        if !is_standing(&steps[k]) {
            k += 1;
            continue;
        }
        let end = k + steps[k..].iter().take_while(|s| is_standing(s)).count();
        let total: f64 = steps[k..end].iter().map(|s| s.dt_s).sum();
        let mut stood = 0.0;
        for (j, s) in steps.iter().enumerate().take(end).skip(k) {
            out[j] = Some(Standstill {
                standing_s: stood,
                launch: j + 1 == end && end < steps.len(),
                remaining_s: Some(total - stood),
            });
            stood += s.dt_s;
        }
        k = end;
    }
    out
}

impl Drive {
    /// Builds the drive. Errors name the time where the cycle cannot be followed.
    pub fn new(
        pt: &Powertrain,
        cycle: &Cycle,
        aux: &LoadProfile,
        esc: &LoadProfile,
    ) -> Result<Drive> {
        pt.vehicle.validate()?;
        pt.gearbox.validate()?;
        let gears = pt.gearbox.gears();
        let gears_from_rule = cycle.gear.is_none();
        if gears_from_rule {
            pt.shift.validate(gears)?;
        }
        let e = &pt.engine;
        let wheel = wheel_steps(&pt.vehicle, cycle);
        let r_w = pt.vehicle.wheel_radius_m;
        let eta = pt.gearbox.efficiency;
        let floor = pt.shift.min_engine_speed_radps.max(e.idle_speed);
        let demand = |g: u8, tw: f64| {
            let r = pt.gearbox.overall(g);
            if tw >= 0.0 {
                tw / (r * eta)
            } else {
                tw * eta / r
            }
        };
        // Torque the alternator's no-load drag puts on the engine at engine speed `w`.
        let rho = pt.alternator.pulley_ratio;
        let drag_at = |w: f64| pt.alternator.drag.eval(rho * w) / w;
        let view = pt.as_ref();
        let mut steps = Vec::with_capacity(wheel.len());
        let mut prev_gear = 1u8;
        for ws in &wheel {
            let t = ws.time_s;
            let omega_w = ws.speed_mps / r_w;
            let tw = ws.load.total_n() * r_w;
            let p_w = ws.power_w();
            let moving = ws.speed_mps > 1e-9;
            let gear = match ws.gear {
                Some(g) => g,
                None if !moving => 0,
                None => {
                    let mut g = pt.shift.by_speed(prev_gear, ws.speed_mps);
                    let w = |g: u8| pt.gearbox.overall(g) * omega_w;
                    while g < gears && w(g) > e.max_speed {
                        g += 1;
                    }
                    while g > 1 && w(g) < floor {
                        g -= 1;
                    }
                    while g > 1
                        && tw > 0.0
                        && demand(g, tw) + drag_at(w(g).max(e.idle_speed))
                            > e.max_torque.eval(w(g).max(e.idle_speed))
                        && w(g - 1) <= e.max_speed
                    {
                        g -= 1;
                    }
                    prev_gear = g;
                    g
                }
            };
            let infeasible = |problem: String| Error::CycleInfeasible { time_s: t, problem };
            let (clutch, omega_ice, omega_in, t_ps) = if gear == 0 {
                if p_w > 1e-6 {
                    return Err(infeasible(format!(
                        "the cycle demands {:.1} kW at the wheels in neutral; give a gear for this sample",
                        p_w / 1e3
                    )));
                }
                (Clutch::Open, e.idle_speed, 0.0, 0.0)
            } else {
                let w_in = pt.gearbox.overall(gear) * omega_w;
                if w_in > e.max_speed {
                    return Err(infeasible(format!(
                        "in gear {gear} at {:.1} km/h the engine would turn at {:.0} rpm, above its highest speed {:.0} rpm",
                        ws.speed_mps * 3.6,
                        w_in / RPM,
                        e.max_speed / RPM
                    )));
                }
                if w_in >= e.idle_speed {
                    (Clutch::Closed, w_in, w_in, demand(gear, tw))
                } else if tw > 0.0 {
                    (Clutch::Slipping, e.idle_speed, w_in, demand(gear, tw))
                } else {
                    (Clutch::Open, e.idle_speed, w_in, 0.0)
                }
            };
            let t_max = e.max_torque.eval(omega_ice);
            let t_drag = drag_at(omega_ice);
            if t_ps + t_drag > t_max {
                return Err(infeasible(format!(
                    "the primary shaft needs {t_ps:.1} N·m (plus {t_drag:.1} N·m of alternator drag) in gear {gear} at {:.0} rpm ({:.1} km/h, {:+.2} m/s²) but the engine gives at most {t_max:.1} N·m; \
                     the vehicle is too heavy or the engine too small for this cycle",
                    omega_ice / RPM,
                    ws.speed_mps * 3.6,
                    ws.accel_mps2
                )));
            }
            steps.push(view.complete(DriveStep {
                time_s: t,
                dt_s: ws.dt_s,
                speed_mps: ws.speed_mps,
                accel_mps2: ws.accel_mps2,
                wheel_power_w: p_w,
                gear,
                clutch,
                omega_ice,
                omega_in,
                t_ps,
                i_aux: aux.at(t).0,
                p_aux_w: aux.at(t).1,
                ..DriveStep::default()
            }));
        }
        match esc {
            LoadProfile::Generator(g) => {
                g.validate()?;
                let draws = g.draws(
                    steps
                        .iter()
                        .map(|s| (s.time_s, s.dt_s, s.t_ps / s.t_ice_max, s.omega_ice)),
                );
                for (s, (i, p)) in steps.iter_mut().zip(draws) {
                    (s.i_esc, s.p_esc_w) = (i, p);
                }
            }
            other => {
                for s in steps.iter_mut() {
                    (s.i_esc, s.p_esc_w) = other.at(s.time_s);
                }
            }
        }
        for s in &steps {
            for (name, v, unit) in [
                ("aux current", s.i_aux, "A"),
                ("aux power", s.p_aux_w, "W"),
                ("eSC current", s.i_esc, "A"),
                ("eSC power", s.p_esc_w, "W"),
            ] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(Error::Parameter {
                        name: format!("loads: {name} at t = {} s", s.time_s),
                        value: v,
                        problem: format!("loads must be finite and ≥ 0 {unit}"),
                    });
                }
            }
        }
        let fuel_axis = e.fuel.y_axis().clone();
        let mut fuel_cuts = vec![0.0; steps.len() * fuel_axis.len()];
        let eta_axis = pt.alternator.efficiency.y_axis().clone();
        let mut eta_cuts = vec![0.0; steps.len() * eta_axis.len()];
        for (k, s) in steps.iter().enumerate() {
            view.cut_maps(
                s,
                &mut fuel_cuts[k * fuel_axis.len()..(k + 1) * fuel_axis.len()],
                &mut eta_cuts[k * eta_axis.len()..(k + 1) * eta_axis.len()],
            );
        }
        let nf = fuel_axis.len();
        let cuts = |maps: &[&crate::table::Table2]| {
            let mut out = vec![0.0; steps.len() * maps.len() * nf];
            for (k, s) in steps.iter().enumerate() {
                for (m, map) in maps.iter().enumerate() {
                    let at = (k * maps.len() + m) * nf;
                    map.cut_at_x(s.omega_ice, &mut out[at..at + nf]);
                }
            }
            out
        };
        let cost_cuts = e
            .cost_map()
            .map_err(|err| err.in_section("engine"))?
            .map(|c| cuts(&[&c]));
        let emission_cuts = e.emissions.as_ref().map(|m| cuts(&[&m.hc, &m.co, &m.nox]));
        Ok(Drive {
            cycle_name: cycle.name.clone(),
            stands: standstills(&steps),
            start_stop: None,
            steps,
            speed_ends_mps: (cycle.speed_mps[0], cycle.speed_mps[cycle.len() - 1]),
            gears_from_rule,
            fuel_axis,
            fuel_cuts,
            cost_cuts,
            emission_cuts,
            eta_axis,
            eta_cuts,
            lhv_j_per_kg: e.lhv_j_per_kg,
            pulley_ratio: pt.alternator.pulley_ratio,
            alt_map_voltage_v: pt.alternator.map_voltage_v,
            bus_max_v: pt.alternator.regulator_max_v,
            bus_min_v: pt.alternator.regulator_min_v,
        })
    }

    /// The battery's figures for step `k` from state `(soc, u_p)`: its tables at `soc`, its
    /// polarisation branch at `u_p` (V) over the step, and the regulator's top on this bus.
    #[inline]
    pub fn battery_at(
        &self,
        battery: &crate::battery::Battery,
        k: usize,
        soc: f64,
        u_p: crate::battery::PolarisationState,
    ) -> crate::battery::BatteryAt {
        battery.at_step(soc, u_p, self.steps[k].dt_s, self.bus_min_v, self.bus_max_v)
    }

    /// Number of steps.
    pub fn len(&self) -> usize {
        self.steps.len()
    }

    /// Step `k`'s place in its standstill, `None` while moving.
    #[inline]
    pub fn standstill(&self, k: usize) -> Option<Standstill> {
        self.stands[k]
    }

    /// Where the engine may be stopped at step `k`, with the system's figures: a standstill
    /// step stood for at least the delay, unless the engine was already restarted in this
    /// standstill (`cranked`).
    #[inline]
    pub fn may_stop(&self, k: usize, cranked: bool) -> Option<(StartStop, Standstill)> {
        emsopt_controller::start_stop::may_stop(self.start_stop, self.stands[k], cranked)
    }

    /// True when the drive has no step.
    pub fn is_empty(&self) -> bool {
        self.steps.is_empty()
    }

    /// Step `k` with its map cuts.
    #[inline]
    pub fn view(&self, k: usize) -> StepView<'_> {
        let nf = self.fuel_axis.len();
        let ne = self.eta_axis.len();
        let axis = self.fuel_axis.as_ref();
        let fuel = Cut {
            axis,
            values: &self.fuel_cuts[k * nf..(k + 1) * nf],
        };
        StepView {
            step: &self.steps[k],
            fuel,
            cost: self.cost_cuts.as_ref().map(|c| Cut {
                axis,
                values: &c[k * nf..(k + 1) * nf],
            }),
            emissions: self.emission_cuts.as_ref().map(|c| {
                let at = |m: usize| Cut {
                    axis,
                    values: &c[(3 * k + m) * nf..(3 * k + m + 1) * nf],
                };
                [at(0), at(1), at(2)]
            }),
            eta: Cut {
                axis: self.eta_axis.as_ref(),
                values: &self.eta_cuts[k * ne..(k + 1) * ne],
            },
            lhv: self.lhv_j_per_kg,
            rho: self.pulley_ratio,
            u_alt_map: self.alt_map_voltage_v,
        }
    }

    /// Whether the engine has HC/CO/NOx maps (the steps' flows then carry their rates).
    pub fn has_emissions(&self) -> bool {
        self.emission_cuts.is_some()
    }

    /// Distance, m.
    pub fn distance_m(&self) -> f64 {
        self.steps.iter().map(|s| s.speed_mps * s.dt_s).sum()
    }

    /// Duration, s.
    pub fn duration_s(&self) -> f64 {
        self.steps.iter().map(|s| s.dt_s).sum()
    }
}
