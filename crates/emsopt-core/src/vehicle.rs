//! Longitudinal vehicle dynamics at the wheel, and the wheel energies of a cycle.
//!
//! The cycle is taken interval by interval: over `[t_i, t_{i+1}]` the speed is the mean
//! `v̄ = (v_i + v_{i+1})/2` and the acceleration the forward difference
//! `a = (v_{i+1} − v_i)/Δt`. With this scheme `Σ m_eff·a·v̄·Δt` is exactly the change of
//! kinetic energy `½·m_eff·(v_N² − v_0²)`, and `Σ v̄·Δt` the trapezoidal distance.

use crate::cycle::Cycle;
use crate::error::{Error, Result};
use serde::Serialize;

/// Vehicle body and wheels, in SI.
///
/// The road load is given one of two ways ([`Resistance`]): by the body's figures or by
/// coast-down coefficients. A scenario's `[vehicle]` gives the coefficients as WLTP type
/// approval states them, per km/h; `emsopt_io` converts them once.
#[derive(Clone, Debug, PartialEq)]
pub struct Vehicle {
    /// Test mass, kg.
    pub mass_kg: f64,
    /// How the road load is given.
    pub resistance: Resistance,
    /// Wheel rolling radius r_w, m.
    pub wheel_radius_m: f64,
    /// Rotating inertia J_rot referred to the wheels, kg·m².
    pub rotating_inertia_kgm2: f64,
    /// Air density ρ_air, kg/m³.
    pub air_density_kgm3: f64,
    /// Gravitational acceleration g, m/s².
    pub gravity_mps2: f64,
}

/// How a vehicle's road load is given.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Resistance {
    /// By the body: C_d, A_f (m²), C_rr.
    Body {
        /// C_d, –.
        drag_coefficient: f64,
        /// A_f, m².
        frontal_area_m2: f64,
        /// C_rr, –.
        rolling_resistance: f64,
    },
    /// By coast-down coefficients `F = f0 + f1·v + f2·v²` (v in m/s, flat road).
    CoastDown {
        /// f0, N.
        f0_n: f64,
        /// f1, N/(m/s).
        f1_n_per_mps: f64,
        /// f2, N/(m/s)².
        f2_n_per_mps2: f64,
    },
}

impl Resistance {
    /// The figures with their names, in SI.
    fn named(&self) -> [(&'static str, f64); 3] {
        match *self {
            Resistance::Body {
                drag_coefficient,
                frontal_area_m2,
                rolling_resistance,
            } => [
                ("drag_coefficient", drag_coefficient),
                ("frontal_area_m2", frontal_area_m2),
                ("rolling_resistance", rolling_resistance),
            ],
            Resistance::CoastDown {
                f0_n,
                f1_n_per_mps,
                f2_n_per_mps2,
            } => [
                ("f0_n", f0_n),
                ("f1_n_per_mps", f1_n_per_mps),
                ("f2_n_per_mps2", f2_n_per_mps2),
            ],
        }
    }
}

impl Default for Vehicle {
    fn default() -> Self {
        Vehicle::advisor_small_car()
    }
}

impl Vehicle {
    /// ADVISOR's small car (VEH_SMCAR + WH_SMCAR: 1994 Saturn SL1), with the EPA test mass
    /// suggested in VEH_SMCAR.m, (2325 + 300 lb)/2.205 = 1191 kg.
    pub fn advisor_small_car() -> Self {
        Vehicle {
            mass_kg: 1191.0,
            resistance: Resistance::Body {
                drag_coefficient: 0.335,
                frontal_area_m2: 2.0,
                rolling_resistance: 0.009,
            },
            wheel_radius_m: 0.282,
            rotating_inertia_kgm2: 3.2639,
            air_density_kgm3: 1.2,
            gravity_mps2: 9.81,
        }
    }

    /// Checks every figure is finite and in its physical range.
    pub fn validate(&self) -> Result<()> {
        let positive = [
            ("mass_kg", self.mass_kg),
            ("wheel_radius_m", self.wheel_radius_m),
            ("air_density_kgm3", self.air_density_kgm3),
            ("gravity_mps2", self.gravity_mps2),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::Parameter {
                    name: name.into(),
                    value: v,
                    problem: "must be a positive number".into(),
                });
            }
        }
        let mut non_negative = vec![("rotating_inertia_kgm2", self.rotating_inertia_kgm2)];
        non_negative.extend(self.resistance.named());
        for (name, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::Parameter {
                    name: name.into(),
                    value: v,
                    problem: "must be a non-negative number".into(),
                });
            }
        }
        Ok(())
    }

    /// Effective mass `m_eff = m + J_rot / r_w²`, kg.
    pub fn effective_mass_kg(&self) -> f64 {
        self.mass_kg + self.rotating_inertia_kgm2 / (self.wheel_radius_m * self.wheel_radius_m)
    }

    /// Tractive force at the wheels and its parts, N, θ = atan(grade):
    /// `F_w = m_eff·a + F_drag + F_roll + m·g·sin θ`, with, by the body's figures,
    /// `F_drag = ½·ρ·C_d·A_f·v²` and `F_roll = m·g·C_rr·cos θ`; by coast-down coefficients,
    /// `F_drag = f2·v²` and `F_roll = (f0 + f1·v)·cos θ` (the speed-linear part booked as
    /// rolling: coast-down does not separate it). No rolling force at standstill.
    pub fn road_load(&self, v: f64, a: f64, grade: f64) -> RoadLoad {
        let theta = grade.atan();
        let inertia = self.effective_mass_kg() * a;
        let (drag, rolling) = match self.resistance {
            Resistance::Body {
                drag_coefficient,
                frontal_area_m2,
                rolling_resistance,
            } => (
                0.5 * self.air_density_kgm3 * drag_coefficient * frontal_area_m2 * v * v,
                self.mass_kg * self.gravity_mps2 * rolling_resistance * theta.cos(),
            ),
            Resistance::CoastDown {
                f0_n,
                f1_n_per_mps,
                f2_n_per_mps2,
            } => (
                f2_n_per_mps2 * v * v,
                (f0_n + f1_n_per_mps * v) * theta.cos(),
            ),
        };
        let climbing = self.mass_kg * self.gravity_mps2 * theta.sin();
        RoadLoad {
            inertia_n: inertia,
            drag_n: drag,
            rolling_n: if v > 0.0 { rolling } else { 0.0 },
            climbing_n: climbing,
        }
    }
}

/// The parts of the tractive force, N.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoadLoad {
    /// `m_eff·a`.
    pub inertia_n: f64,
    /// `½·ρ·C_d·A_f·v²`.
    pub drag_n: f64,
    /// `m·g·C_rr·cos θ` (zero at standstill).
    pub rolling_n: f64,
    /// `m·g·sin θ`.
    pub climbing_n: f64,
}

impl RoadLoad {
    /// Total `F_w`, N.
    pub fn total_n(&self) -> f64 {
        self.inertia_n + self.drag_n + self.rolling_n + self.climbing_n
    }
}

/// One interval of a cycle at the wheel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelStep {
    /// Start time, s.
    pub time_s: f64,
    /// Interval length Δt, s.
    pub dt_s: f64,
    /// Mean speed v̄, m/s.
    pub speed_mps: f64,
    /// Acceleration, m/s².
    pub accel_mps2: f64,
    /// Grade (fraction) at the start of the interval.
    pub grade: f64,
    /// Gear prescribed by the cycle at the start of the interval, if any.
    pub gear: Option<u8>,
    /// Force at the wheels and its parts.
    pub load: RoadLoad,
}

impl WheelStep {
    /// Power at the wheels `F_w·v̄`, W (negative when the vehicle must be braked).
    pub fn power_w(&self) -> f64 {
        self.load.total_n() * self.speed_mps
    }
}

/// The cycle as intervals at the wheel (one fewer than the samples).
pub fn wheel_steps(vehicle: &Vehicle, cycle: &Cycle) -> Vec<WheelStep> {
    (0..cycle.len() - 1)
        .map(|i| {
            let dt = cycle.time_s[i + 1] - cycle.time_s[i];
            let (va, vb) = (cycle.speed_mps[i], cycle.speed_mps[i + 1]);
            let v = 0.5 * (va + vb);
            let a = (vb - va) / dt;
            let grade = cycle.grade.as_ref().map_or(0.0, |g| g[i]);
            WheelStep {
                time_s: cycle.time_s[i],
                dt_s: dt,
                speed_mps: v,
                accel_mps2: a,
                grade,
                gear: cycle.gear.as_ref().map(|g| g[i]),
                load: vehicle.road_load(v, a, grade),
            }
        })
        .collect()
}

/// Wheel energies over a cycle, J.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct WheelEnergy {
    /// Duration, s.
    pub duration_s: f64,
    /// Distance, m.
    pub distance_m: f64,
    /// Positive traction energy `Σ max(F_w·v̄, 0)·Δt`.
    pub traction_j: f64,
    /// Energy to be taken away by braking `Σ max(−F_w·v̄, 0)·Δt`.
    pub braking_j: f64,
    /// Aerodynamic drag energy.
    pub drag_j: f64,
    /// Rolling resistance energy.
    pub rolling_j: f64,
    /// Net climbing energy (potential energy gained).
    pub climbing_j: f64,
    /// Change of kinetic energy including rotating parts, `½·m_eff·(v_N² − v_0²)`.
    pub kinetic_change_j: f64,
}

/// Sums the wheel energies of a cycle.
pub fn wheel_energy(vehicle: &Vehicle, cycle: &Cycle) -> WheelEnergy {
    let mut e = WheelEnergy {
        duration_s: cycle.duration_s(),
        ..Default::default()
    };
    for s in wheel_steps(vehicle, cycle) {
        let p = s.power_w();
        e.distance_m += s.speed_mps * s.dt_s;
        e.traction_j += p.max(0.0) * s.dt_s;
        e.braking_j += (-p).max(0.0) * s.dt_s;
        e.drag_j += s.load.drag_n * s.speed_mps * s.dt_s;
        e.rolling_j += s.load.rolling_n * s.speed_mps * s.dt_s;
        e.climbing_j += s.load.climbing_n * s.speed_mps * s.dt_s;
    }
    let (v0, vn) = (cycle.speed_mps[0], cycle.speed_mps[cycle.len() - 1]);
    e.kinetic_change_j = 0.5 * vehicle.effective_mass_kg() * (vn * vn - v0 * v0);
    e
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cycle::MAX_GEAR;

    #[test]
    fn wheel_energy_closes_on_a_trip() {
        let v = Vehicle::advisor_small_car();
        let t: Vec<f64> = (0..=60).map(|i| i as f64).collect();
        let s: Vec<f64> = t
            .iter()
            .map(|&t| 15.0 * (std::f64::consts::PI * t / 60.0).sin().powi(2))
            .collect();
        let c = Cycle::new("x", t, s, None, None, MAX_GEAR).unwrap();
        let e = wheel_energy(&v, &c);
        // traction − braking = ΔKE + drag + rolling + climbing, exactly for this scheme.
        let lhs = e.traction_j - e.braking_j;
        let rhs = e.kinetic_change_j + e.drag_j + e.rolling_j + e.climbing_j;
        assert!((lhs - rhs).abs() < 1e-6 * e.traction_j, "{lhs} vs {rhs}");
        assert!(e.braking_j > 0.0 && e.traction_j > e.braking_j);
    }

    /// Coast-down coefficients that state the body's road load (f0 = m·g·C_rr, f1 = 0,
    /// f2 = ½·ρ·C_d·A_f) give its forces, on a slope too.
    #[test]
    fn coast_down_of_the_body_is_the_body() {
        let body = Vehicle::advisor_small_car();
        let coast = Vehicle {
            resistance: Resistance::CoastDown {
                f0_n: 1191.0 * 9.81 * 0.009,
                f1_n_per_mps: 0.0,
                f2_n_per_mps2: 0.5 * 1.2 * 0.335 * 2.0,
            },
            ..body.clone()
        };
        assert!(coast.validate().is_ok());
        for (v, a, grade) in [(0.0, 1.0, 0.0), (13.9, 0.3, 0.0), (25.0, -0.5, 0.06)] {
            let (x, y) = (body.road_load(v, a, grade), coast.road_load(v, a, grade));
            assert!((x.total_n() - y.total_n()).abs() <= 1e-12 * x.total_n().abs().max(1.0));
            assert!((x.drag_n - y.drag_n).abs() <= 1e-12 * x.drag_n.max(1.0));
        }
        let bad = Vehicle {
            resistance: Resistance::CoastDown {
                f0_n: 100.0,
                f1_n_per_mps: -1.0,
                f2_n_per_mps2: 0.4,
            },
            ..body
        };
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .contains("f1_n_per_mps"));
    }

    #[test]
    fn constant_speed_on_flat_road() {
        let v = Vehicle::advisor_small_car();
        let c = Cycle::new(
            "c",
            vec![0.0, 100.0],
            vec![20.0, 20.0],
            None,
            None,
            MAX_GEAR,
        )
        .unwrap();
        let e = wheel_energy(&v, &c);
        let drag = 0.5 * 1.2 * 0.335 * 2.0 * 20f64.powi(3) * 100.0;
        assert!((e.drag_j - drag).abs() < 1e-6);
        assert!((e.rolling_j - 1191.0 * 9.81 * 0.009 * 2000.0).abs() < 1e-6);
        assert_eq!(e.distance_m, 2000.0);
        assert_eq!(e.braking_j, 0.0);
    }
}
