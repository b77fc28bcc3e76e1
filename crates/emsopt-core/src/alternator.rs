//! The alternator: efficiency map `η(ω_alt, I)`, maximum current `I_max(ω_alt)`, pulley.
//!
//! A measured map can be given as tables. No public claw-pole map exists, so by default
//! [`ClawPoleModel`] builds the tables from a documented loss model. Its output is an
//! **assumption**, calibrated to one public figure (the EU 2017/785 baseline efficiency),
//! and every result that uses it says so.
//!
//! Electrical power `P_e = U_bus·I`, mechanical `P_m = P_drag(ω_alt) + P_e / η(ω_alt, I)`,
//! torque at the alternator shaft `T_alt = P_m / ω_alt`. `P_drag` is the no-load drag
//! (bearings, fan) that the machine draws at any current, also at zero; `η` covers the
//! losses that come with generating (rectifier, copper, field, iron). A measured map
//! usually includes everything in `η`: then the drag is zero unless the user gives one.

use crate::error::{Error, Result};
use crate::table::{OutOfRange, Table1, Table2};

/// rpm → rad/s.
pub const RPM: f64 = std::f64::consts::PI / 30.0;

/// Where the alternator tables come from.
#[derive(Clone, Debug, PartialEq)]
pub enum AlternatorSource {
    /// Tables read from a file the user gave.
    Measured(String),
    /// Tables built by the assumed loss model.
    Assumed(ClawPoleModel),
}

/// A generating-only alternator on the engine's belt.
#[derive(Clone, Debug, PartialEq)]
pub struct Alternator {
    /// `η(ω_alt [rad/s], I [A])`, –; the current axis starts above 0.
    pub efficiency: Table2,
    /// `I_max(ω_alt [rad/s])`, A; zero below cut-in.
    pub max_current: Table1,
    /// No-load drag `P_drag(ω_alt [rad/s])`, W, drawn at any current.
    pub drag: Table1,
    /// Pulley ratio ρ = ω_alt / ω_ice, –.
    pub pulley_ratio: f64,
    /// The output voltage at which `efficiency` holds, V: the losses
    /// `U_map·I·(1/η − 1)` depend on current and speed, not on the voltage.
    pub map_voltage_v: f64,
    /// Largest rate of rise of the output current, A/s (+∞: none, the default; a fall is
    /// free): the regulator's load-response control ([`Alternator::with_rate_limit`]).
    pub rate_limit_a_per_s: f64,
    /// The regulator's highest bus voltage, V (+∞: an unregulated bus, the default): a
    /// charge current that would lift the battery's terminals above it is not admissible
    /// ([`Alternator::with_regulator`], [`BatteryAt::regulated`](crate::battery::BatteryAt::regulated)).
    pub regulator_max_v: f64,
    /// The regulator's lowest bus voltage, V (−∞: no lower edge, the default): while the
    /// alternator delivers short of a limit the bus stays at or above it, so a step's
    /// admissible currents are `{0} ∪ [I_min, I_hi]`
    /// ([`BatteryAt::bus_min_v`](crate::battery::BatteryAt::bus_min_v)).
    pub regulator_min_v: f64,
    /// Provenance of the tables.
    pub source: AlternatorSource,
}

impl Alternator {
    /// Builds an alternator, checking efficiencies in (0, 1], currents and drag ≥ 0, ρ > 0,
    /// the map's voltage > 0.
    pub fn new(
        efficiency: Table2,
        max_current: Table1,
        drag: Table1,
        pulley_ratio: f64,
        map_voltage_v: f64,
        source: AlternatorSource,
    ) -> Result<Self> {
        if !(map_voltage_v.is_finite() && map_voltage_v > 0.0) {
            return Err(Error::Parameter {
                name: "map_voltage_v".into(),
                value: map_voltage_v,
                problem: "must be the positive voltage (V) the efficiency map was measured at"
                    .into(),
            });
        }
        if let Some(i) = drag.values().iter().position(|&p| p < 0.0) {
            return Err(Error::Table {
                table: drag.name().into(),
                problem: format!("value {i} is {} W; the drag must be ≥ 0", drag.values()[i]),
            });
        }
        if let Some(i) = efficiency
            .values()
            .iter()
            .position(|&e| !(e > 0.0 && e <= 1.0))
        {
            return Err(Error::Table {
                table: efficiency.name().into(),
                problem: format!(
                    "value {i} is {}; efficiencies must lie in (0, 1]",
                    efficiency.values()[i]
                ),
            });
        }
        if efficiency.y_axis().min() <= 0.0 {
            return Err(Error::Table {
                table: efficiency.name().into(),
                problem: "the current axis must start above 0 A (η is undefined at zero current)"
                    .into(),
            });
        }
        if let Some(i) = max_current.values().iter().position(|&c| c < 0.0) {
            return Err(Error::Table {
                table: max_current.name().into(),
                problem: format!(
                    "value {i} is {} A; currents must be ≥ 0",
                    max_current.values()[i]
                ),
            });
        }
        if !(pulley_ratio.is_finite() && pulley_ratio > 0.0) {
            return Err(Error::Parameter {
                name: "pulley_ratio".into(),
                value: pulley_ratio,
                problem: "must be a positive number".into(),
            });
        }
        Ok(Alternator {
            efficiency,
            max_current,
            drag,
            pulley_ratio,
            map_voltage_v,
            rate_limit_a_per_s: f64::INFINITY,
            regulator_max_v: f64::INFINITY,
            regulator_min_v: f64::NEG_INFINITY,
            source,
        })
    }

    /// This alternator on a regulated bus whose voltage it holds inside
    /// `[min_v, max_v]` (V, each within 10.6..=16 V, the range LIN alternators regulate in,
    /// and `min_v < max_v`); an edge left out (`None`) is not modelled: no lower edge, or an
    /// unregulated top (the paper's current-source view).
    pub fn with_regulator(self, min_v: Option<f64>, max_v: Option<f64>) -> Result<Self> {
        let check = |name: &str, v: Option<f64>, none: f64| {
            match v {
            None => Ok(none),
            Some(v) if (10.6..=16.0).contains(&v) => Ok(v),
            Some(v) => Err(Error::Parameter {
                name: name.into(),
                value: v,
                problem: "must be a regulator's voltage within 10.6..=16 V (the range LIN alternators regulate in); leave the key out for no such edge".into(),
            }),
        }
        };
        let regulator_min_v = check("regulator_min_v", min_v, f64::NEG_INFINITY)?;
        let regulator_max_v = check("regulator_max_v", max_v, f64::INFINITY)?;
        if regulator_min_v >= regulator_max_v {
            return Err(Error::Parameter {
                name: "regulator_min_v".into(),
                value: regulator_min_v,
                problem: format!(
                    "must be below regulator_max_v ({regulator_max_v} V): the window is [regulator_min_v, regulator_max_v]"
                ),
            });
        }
        Ok(Alternator {
            regulator_min_v,
            regulator_max_v,
            ..self
        })
    }

    /// This alternator with its current's rate of rise limited to `rate` A/s (> 0), or
    /// unlimited with `None`.
    pub fn with_rate_limit(self, rate: Option<f64>) -> Result<Self> {
        match rate {
            None => Ok(Alternator {
                rate_limit_a_per_s: f64::INFINITY,
                ..self
            }),
            Some(r) if r.is_finite() && r > 0.0 => Ok(Alternator {
                rate_limit_a_per_s: r,
                ..self
            }),
            Some(r) => Err(Error::Parameter {
                name: "current_rate_limit_a_per_s".into(),
                value: r,
                problem: "must be a positive rate (A/s); leave the key out for no limit".into(),
            }),
        }
    }

    /// Whether the tables are an assumed model rather than measured data.
    pub fn is_assumed(&self) -> bool {
        matches!(self.source, AlternatorSource::Assumed(_))
    }

    /// Mechanical power, W, to deliver `i` A at `u` V at shaft speed `w` rad/s:
    /// `P_drag + U_map·I/η + (U − U_map)·I`, the losses those of the map.
    pub fn mech_power(&self, w: f64, i: f64, u: f64) -> f64 {
        let drag = self.drag.eval(w);
        if i <= 0.0 {
            drag
        } else {
            let u_map = self.map_voltage_v;
            drag + u_map * i / self.efficiency.eval(w, i) + (u - u_map) * i
        }
    }

    /// No drag: a zero table over the efficiency map's speeds.
    pub fn no_drag(efficiency: &Table2) -> Result<Table1> {
        let x = efficiency.x_axis().nodes().to_vec();
        let n = x.len();
        Table1::new("alternator drag (none)", x, vec![0.0; n], OutOfRange::Clamp)
    }
}

/// Loss model of a 14 V claw-pole (Lundell) alternator with diode rectifier.
///
/// The curve is written in rpm, the unit of its reference speed (6000 rpm) and of the
/// ISO 8854 test points: the model holds its speeds in rad/s and evaluates the curve at
/// `n = ω/RPM`. With `n` the shaft speed in rpm, `I` the output current, `x = min(I / I_max(n), 1)` the
/// load fraction and `k` the calibration factor:
///
/// `P_loss = 2·U_d·I + k·[ R_s·I² + (P_f + P_fe·(n/6000)^1.5)·(0.2 + 0.8·x)
///           + P_fr·(n/6000) + P_w·(n/6000)³ ]`  (W)
///
/// (diodes, stator copper, field and iron growing with the flux the load needs, bearing
/// friction, windage), `η = U·I / (U·I + P_loss)` at the nominal voltage `U`. Friction and
/// windage, `k·[P_fr·(n/6000) + P_w·(n/6000)³]`, do not depend on the current: they become
/// the no-load drag, and the tabulated `η` covers the rest, so the total at every current
/// is the loss above.
/// `I_max(n) = I_sat·(1 − (n_0/n)^p)` above the cut-in speed `n_0`, zero below, with `I_sat`
/// chosen so that `I_max(6000 rpm)` is the rated current. `k` is solved so that the
/// weighted efficiency at half the rated current over the ISO 8854 points of EU 2017/785
/// (1800/3000/6000/10000 rpm, weights 0.25/0.40/0.25/0.10) equals `target_efficiency`.
#[derive(Clone, Debug, PartialEq)]
pub struct ClawPoleModel {
    /// Rated current at 6000 rpm, A (assumed).
    pub rated_current_a: f64,
    /// Cut-in speed, rad/s (ADVISOR GC_14VCP_CUSTOM: 1300 rpm).
    pub cut_in_speed_radps: f64,
    /// Highest shaft speed, rad/s (assumed: 18 000 rpm).
    pub max_speed_radps: f64,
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

/// The claw-pole model's cut-in speed, rpm, as ADVISOR's GC_14VCP_CUSTOM gives it.
pub const CLAW_POLE_CUT_IN_SPEED_RPM: f64 = 1300.0;
/// The claw-pole model's highest shaft speed, rpm (assumed).
pub const CLAW_POLE_MAX_SPEED_RPM: f64 = 18000.0;

impl Default for ClawPoleModel {
    fn default() -> Self {
        ClawPoleModel {
            rated_current_a: 150.0,
            cut_in_speed_radps: CLAW_POLE_CUT_IN_SPEED_RPM * RPM,
            max_speed_radps: CLAW_POLE_MAX_SPEED_RPM * RPM,
            shape_exponent: 2.5,
            diode_drop_v: 0.85,
            stator_resistance_ohm: 0.010,
            field_power_w: 50.0,
            iron_loss_w: 120.0,
            friction_loss_w: 25.0,
            windage_loss_w: 50.0,
            nominal_voltage_v: 14.3,
            target_efficiency: 0.67,
        }
    }
}

/// ISO 8854 test speeds (rpm) and EU 2017/785 weights.
pub const ISO8854_POINTS: [(f64, f64); 4] = [
    (1800.0, 0.25),
    (3000.0, 0.40),
    (6000.0, 0.25),
    (10000.0, 0.10),
];

impl ClawPoleModel {
    fn validate(&self) -> Result<()> {
        let fields = [
            ("claw_pole.rated_current_a", self.rated_current_a, true),
            (
                "claw_pole.cut_in_speed_radps",
                self.cut_in_speed_radps,
                true,
            ),
            ("claw_pole.max_speed_radps", self.max_speed_radps, true),
            ("claw_pole.shape_exponent", self.shape_exponent, true),
            ("claw_pole.diode_drop_v", self.diode_drop_v, false),
            (
                "claw_pole.stator_resistance_ohm",
                self.stator_resistance_ohm,
                false,
            ),
            ("claw_pole.field_power_w", self.field_power_w, false),
            ("claw_pole.iron_loss_w", self.iron_loss_w, false),
            ("claw_pole.friction_loss_w", self.friction_loss_w, false),
            ("claw_pole.windage_loss_w", self.windage_loss_w, false),
            ("claw_pole.nominal_voltage_v", self.nominal_voltage_v, true),
            ("claw_pole.target_efficiency", self.target_efficiency, true),
        ];
        for (name, v, strictly) in fields {
            if !v.is_finite() || v < 0.0 || (strictly && v == 0.0) {
                return Err(Error::Parameter {
                    name: name.into(),
                    value: v,
                    problem: if strictly {
                        "must be positive"
                    } else {
                        "must be ≥ 0"
                    }
                    .into(),
                });
            }
        }
        if self.target_efficiency >= 1.0 {
            return Err(Error::Parameter {
                name: "claw_pole.target_efficiency".into(),
                value: self.target_efficiency,
                problem: "must be below 1".into(),
            });
        }
        if self.cut_in_rpm() >= 1800.0 || self.max_speed_radps / RPM <= 10000.0 {
            return Err(Error::Parameter {
                name: "claw_pole.cut_in_speed_radps / max_speed_radps".into(),
                value: self.cut_in_speed_radps,
                problem: "the ISO 8854 points 1800..10000 rpm must lie between cut-in and the highest speed".into(),
            });
        }
        Ok(())
    }

    /// The cut-in speed in the curve's rpm.
    fn cut_in_rpm(&self) -> f64 {
        self.cut_in_speed_radps / RPM
    }

    /// Saturation current `I_sat`, A.
    fn saturation_current(&self) -> f64 {
        self.rated_current_a / (1.0 - (self.cut_in_rpm() / 6000.0).powf(self.shape_exponent))
    }

    /// `I_max`, A, at the shaft speed `omega`, rad/s.
    pub fn max_current(&self, omega: f64) -> f64 {
        self.max_current_rpm(omega / RPM)
    }

    /// `I_max(n)`, A, at `n` rpm.
    fn max_current_rpm(&self, n_rpm: f64) -> f64 {
        let n0 = self.cut_in_rpm();
        if n_rpm <= n0 {
            0.0
        } else {
            self.saturation_current() * (1.0 - (n0 / n_rpm).powf(self.shape_exponent))
        }
    }

    /// Loss power, W, at `n` rpm and `i` A with calibration factor `k`.
    fn loss_w(&self, n_rpm: f64, i: f64, k: f64) -> f64 {
        let imax = self.max_current_rpm(n_rpm);
        let x = if imax > 0.0 { (i / imax).min(1.0) } else { 1.0 };
        let r = n_rpm / 6000.0;
        let flux = 0.2 + 0.8 * x;
        2.0 * self.diode_drop_v * i
            + k * (self.stator_resistance_ohm * i * i
                + (self.field_power_w + self.iron_loss_w * r.powf(1.5)) * flux
                + self.friction_loss_w * r
                + self.windage_loss_w * r * r * r)
    }

    /// No-load drag (friction and windage), W, at `n` rpm with factor `k`.
    fn drag_w(&self, n_rpm: f64, k: f64) -> f64 {
        let r = n_rpm / 6000.0;
        k * (self.friction_loss_w * r + self.windage_loss_w * r * r * r)
    }

    /// Efficiency at `n` rpm and `i` A (> 0) with factor `k`, all losses included.
    fn efficiency(&self, n_rpm: f64, i: f64, k: f64) -> f64 {
        let p = self.nominal_voltage_v * i;
        p / (p + self.loss_w(n_rpm, i, k))
    }

    /// Weighted efficiency over the ISO 8854 points at half rated current.
    pub fn weighted_efficiency(&self, k: f64) -> f64 {
        let i = 0.5 * self.rated_current_a;
        ISO8854_POINTS
            .iter()
            .map(|&(n, w)| w * self.efficiency(n, i, k))
            .sum()
    }

    /// The calibration factor `k` that meets the target weighted efficiency.
    pub fn calibration_factor(&self) -> Result<f64> {
        self.validate()?;
        if self.max_current_rpm(1800.0) < 0.5 * self.rated_current_a {
            return Err(Error::Parameter {
                name: "claw_pole.shape_exponent".into(),
                value: self.shape_exponent,
                problem: format!(
                    "the maximum current at 1800 rpm ({:.1} A) is below half the rated current, so the ISO 8854 point cannot be run; raise the exponent or lower the cut-in speed",
                    self.max_current_rpm(1800.0)
                ),
            });
        }
        let target = self.target_efficiency;
        if self.weighted_efficiency(0.0) < target {
            return Err(Error::Parameter {
                name: "claw_pole.diode_drop_v".into(),
                value: self.diode_drop_v,
                problem: format!(
                    "the rectifier alone gives a weighted efficiency of {:.3}, below the target {target}",
                    self.weighted_efficiency(0.0)
                ),
            });
        }
        let (mut lo, mut hi) = (0.0, 1.0);
        while self.weighted_efficiency(hi) > target {
            hi *= 2.0;
            if hi > 1e6 {
                return Err(Error::Parameter {
                    name: "claw_pole".into(),
                    value: hi,
                    problem:
                        "the loss coefficients are all zero: the target efficiency cannot be met"
                            .into(),
                });
            }
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if self.weighted_efficiency(mid) > target {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo < 1e-13 * hi {
                break;
            }
        }
        Ok(0.5 * (lo + hi))
    }

    /// Tabulates the calibrated model: η (without drag) and the drag on 500 rpm nodes, η
    /// on I_sat/40 current nodes, `I_max` every 50 rpm, all over rad/s.
    pub fn build(&self, pulley_ratio: f64) -> Result<Alternator> {
        let k = self.calibration_factor()?;
        let n_max = self.max_speed_radps / RPM;
        let speeds_rpm: Vec<f64> = {
            let n = (n_max / 500.0).ceil() as usize;
            (0..=n).map(|i| i as f64 * n_max / n as f64).collect()
        };
        let i_top = self.saturation_current();
        let currents: Vec<f64> = (0..=40)
            .map(|j| 1.0 + (i_top - 1.0) * j as f64 / 40.0)
            .collect();
        let eta: Vec<f64> = speeds_rpm
            .iter()
            .flat_map(|&n| currents.iter().map(move |&i| (n, i)))
            .map(|(n, i)| {
                let p = self.nominal_voltage_v * i;
                p / (p + self.loss_w(n, i, k) - self.drag_w(n, k))
            })
            .collect();
        let efficiency = Table2::new(
            "alternator efficiency (assumed claw-pole model)",
            speeds_rpm.iter().map(|n| n * RPM).collect(),
            currents,
            eta,
            OutOfRange::Clamp,
        )?;
        let fine: Vec<f64> = {
            let n = (n_max / 50.0).ceil() as usize;
            (0..=n).map(|i| i as f64 * n_max / n as f64).collect()
        };
        let max_current = Table1::new(
            "alternator maximum current (assumed claw-pole model)",
            fine.iter().map(|n| n * RPM).collect(),
            fine.iter().map(|&n| self.max_current_rpm(n)).collect(),
            OutOfRange::Clamp,
        )?;
        let drag = Table1::new(
            "alternator no-load drag (assumed claw-pole model)",
            speeds_rpm.iter().map(|n| n * RPM).collect(),
            speeds_rpm.iter().map(|&n| self.drag_w(n, k)).collect(),
            OutOfRange::Clamp,
        )?;
        Alternator::new(
            efficiency,
            max_current,
            drag,
            pulley_ratio,
            self.nominal_voltage_v,
            AlternatorSource::Assumed(self.clone()),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn calibrated_to_the_eu_baseline() {
        let m = ClawPoleModel::default();
        let k = m.calibration_factor().unwrap();
        assert!((m.weighted_efficiency(k) - 0.67).abs() < 1e-9);
        // The tables (η without drag, plus the drag) reproduce the model's total efficiency
        // at the ISO points to interpolation accuracy.
        let alt = m.build(2.5).unwrap();
        let (i, u) = (75.0, 14.3);
        let table: f64 = ISO8854_POINTS
            .iter()
            .map(|&(n, w)| w * u * i / alt.mech_power(n * RPM, i, u))
            .sum();
        assert!((table - 0.67).abs() < 0.005, "{table}");
    }

    #[test]
    fn max_current_curve() {
        let m = ClawPoleModel::default();
        assert_eq!(m.max_current(1300.0 * RPM), 0.0);
        assert_eq!(m.max_current(1000.0 * RPM), 0.0);
        assert!((m.max_current(6000.0 * RPM) - 150.0).abs() < 1e-9);
        let mut last = 0.0;
        for n in (1300..18000).step_by(100) {
            let c = m.max_current(n as f64 * RPM);
            assert!(c >= last);
            last = c;
        }
        assert!(m.max_current(1800.0 * RPM) >= 75.0);
    }

    #[test]
    fn efficiency_is_physical() {
        let alt = ClawPoleModel::default().build(2.5).unwrap();
        for &e in alt.efficiency.values() {
            assert!(e > 0.0 && e < 0.9, "{e}");
        }
        assert_eq!(alt.mech_power(300.0, 0.0, 14.0), alt.drag.eval(300.0));
        assert!(alt.drag.eval(300.0) > 0.0);
        let p = alt.mech_power(3000.0 * RPM, 60.0, 14.0);
        assert!(p > 14.0 * 60.0 && p < 14.0 * 60.0 / 0.5);
    }

    #[test]
    fn rejects_impossible_targets() {
        let m = ClawPoleModel {
            diode_drop_v: 5.0,
            ..Default::default()
        };
        assert!(m.calibration_factor().is_err());
        let m = ClawPoleModel {
            shape_exponent: 0.3,
            ..Default::default()
        };
        assert!(m.calibration_factor().is_err());
    }
}
