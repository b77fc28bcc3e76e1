//! The combustion engine: fuel-rate map, full-load and closed-throttle torque, idle and
//! fuel cut-off.
//!
//! Maps measured above some lowest torque `T_1 > 0` (ADVISOR's SI95 starts at 1 bar BMEP,
//! 15.6 N·m) are extended down to `T = 0` by a Willans line, the linear fuel-versus-torque
//! law of spark-ignition engines at fixed speed:
//!
//! `ṁ(0, ω) = max( ṁ(T_1) − T_1·(ṁ(T_2) − ṁ(T_1))/(T_2 − T_1),  ṁ(T_1)·|T_ct| / (|T_ct| + T_1) )`
//!
//! The first term continues the map's own two lowest rows; the second is the line through
//! `(T_ct(ω), 0)` and `(T_1, ṁ(T_1))`, i.e. zero fuel where the engine is dragged at closed
//! throttle. Taking the larger keeps the extension positive even where the map's low rows
//! are padding (constant BSFC, as in ADVISOR's SI41). Between the nodes the map is bilinear.
//! Below zero torque ([`emsopt_controller::step::fuel_rate`]): where the fuel may be cut, it
//! is cut at or below the closed-throttle torque and follows the same Willans line between
//! it and zero torque; where it may not, the engine burns at least `ṁ(0, ω)`.

use crate::error::{Error, Result};
use crate::table::{OutOfRange, Table1, Table2};
pub use emsopt_controller::step::FuelCutRule;

/// Optional pollutant maps, kg/s over the same axes as the fuel map.
#[derive(Clone, Debug, PartialEq)]
pub struct Emissions {
    /// Hydrocarbons.
    pub hc: Table2,
    /// Carbon monoxide.
    pub co: Table2,
    /// Nitrogen oxides.
    pub nox: Table2,
}

/// The prices of the pollutants in the energy management's cost (paper Remark 1):
/// `cost = ṁ_fuel + w_HC·ṁ_HC + w_CO·ṁ_CO + w_NOx·ṁ_NOx`, each weight in kg of fuel per kg of
/// that pollutant (≥ 0). All zero by default: the cost is the fuel.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EmissionWeights {
    /// w_HC, kg fuel per kg HC.
    pub hc: f64,
    /// w_CO, kg fuel per kg CO.
    pub co: f64,
    /// w_NOx, kg fuel per kg NOx.
    pub nox: f64,
}

impl EmissionWeights {
    /// `[hc, co, nox]`.
    pub fn as_array(&self) -> [f64; 3] {
        [self.hc, self.co, self.nox]
    }

    /// Whether any pollutant is priced.
    pub fn any(&self) -> bool {
        self.as_array().iter().any(|&w| w != 0.0)
    }

    /// Checks every weight is finite and ≥ 0.
    pub fn validate(&self) -> Result<()> {
        for (name, w) in ["hc", "co", "nox"].into_iter().zip(self.as_array()) {
            if !(w.is_finite() && w >= 0.0) {
                return Err(Error::Parameter {
                    name: name.into(),
                    value: w,
                    problem: "must be a finite number ≥ 0 (kg of fuel per kg of the pollutant)"
                        .into(),
                });
            }
        }
        Ok(())
    }
}

/// A spark-ignition engine.
#[derive(Clone, Debug, PartialEq)]
pub struct Engine {
    /// Name, for outputs.
    pub name: String,
    /// `ṁ_fuel(ω_ice [rad/s], T_ice [N·m])`, kg/s; torque axis starts at 0.
    pub fuel: Table2,
    /// Full-load torque `T_ice,max(ω)`, N·m.
    pub max_torque: Table1,
    /// The drag torque with the fuel cut, `T_ice,min(ω) ≤ 0`, N·m: the zero-fuel torque
    /// from [`Engine::zero_fuel`]'s source, times the overrun policy's drag share. The fuel
    /// is cut at or below it; between it and the map the engine is fuelled on a line.
    pub min_torque: Table1,
    /// Where the zero-fuel torque came from.
    pub zero_fuel: ZeroFuelTorque,
    /// Of [`Engine::min_torque`]'s speed nodes, how many took their zero-fuel torque from the
    /// map's own Willans line (the others from the closed-throttle table).
    pub zero_fuel_from_map: usize,
    /// The ECU's throttle in overrun.
    pub overrun: Overrun,
    /// Idle speed, rad/s.
    pub idle_speed: f64,
    /// Highest speed, rad/s.
    pub max_speed: f64,
    /// Lowest speed at which the fuel may be cut in gear with the clutch closed, rad/s.
    pub fuel_cut_speed: f64,
    /// Which torques let the fuel be cut (default: at or below the closed-throttle torque).
    pub fuel_cut_rule: FuelCutRule,
    /// Lower heating value Q_lhv, J/kg.
    pub lhv_j_per_kg: f64,
    /// Fuel density, kg/m³.
    pub fuel_density_kg_m3: f64,
    /// HC/CO/NOx maps when the data has them.
    pub emissions: Option<Emissions>,
    /// The pollutants' prices in the cost the energy management minimises.
    pub emission_weights: EmissionWeights,
}

/// The raw map of an engine: a full grid in speed × torque.
#[derive(Clone, Debug, PartialEq)]
pub struct EngineMap {
    /// Speeds, rad/s, increasing.
    pub speed: Vec<f64>,
    /// Torques, N·m, increasing.
    pub torque: Vec<f64>,
    /// Fuel rate, kg/s, `fuel[i·nT + j]` at `(speed_i, torque_j)`.
    pub fuel: Vec<f64>,
    /// Optional `[hc, co, nox]`, kg/s, same layout.
    pub emissions: Option<[Vec<f64>; 3]>,
}

/// Figures other than the map.
#[derive(Clone, Debug, PartialEq)]
pub struct EngineSpec {
    /// Name.
    pub name: String,
    /// Full-load curve: speeds (rad/s) and torques (N·m).
    pub max_torque: (Vec<f64>, Vec<f64>),
    /// Closed-throttle curve: speeds (rad/s) and torques (N·m, ≤ 0).
    pub min_torque: (Vec<f64>, Vec<f64>),
    /// Idle speed, rad/s.
    pub idle_speed: f64,
    /// Fuel cut-off speed, rad/s.
    pub fuel_cut_speed: f64,
    /// Q_lhv, J/kg.
    pub lhv_j_per_kg: f64,
    /// Fuel density, kg/m³.
    pub fuel_density_kg_m3: f64,
    /// Where the zero-fuel (motoring) torque comes from.
    pub zero_fuel: ZeroFuelTorque,
    /// What the ECU does with the throttle in overrun (fuel cut).
    pub overrun: Overrun,
}

/// Where the engine's zero-fuel torque comes from: the torque at which a fuelled engine's
/// fuel reaches zero, which is also the torque it delivers with the fuel cut (spec section 1,
/// third revision: the two are one quantity, from one source).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ZeroFuelTorque {
    /// The Willans line of the map's two lightest rows, extrapolated to zero fuel at each
    /// speed node: `T_0 = T_1 − ṁ(T_1)·(T_2 − T_1)/(ṁ(T_2) − ṁ(T_1))`. Between `T_0` and the
    /// map the marginal fuel is the map's lightest-load slope. Where a node's rows do not
    /// cross zero fuel below zero torque (padding: constant BSFC), that node takes the
    /// closed-throttle table's value; [`Engine::zero_fuel_from_map`] counts the others.
    #[default]
    Map,
    /// The torque-limits file's closed-throttle column (for SI41/SI95 ADVISOR's motoring
    /// correlation). It lies below the map's own line for SI95, so the line from it to the
    /// map is flatter than the map: the engine beats its own map at light load. Kept to
    /// compare with earlier results.
    ClosedThrottleTable,
}

/// What the ECU does with the throttle while the fuel is cut in overrun.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Overrun {
    /// The throttle stays closed: the engine drags at its zero-fuel torque `T_0(ω)`.
    ThrottleClosed,
    /// The throttle opens to cut the pumping loss: the engine drags at
    /// `drag_share · T_0(ω)` (0 < share ≤ 1, the friction's share of the motoring torque),
    /// so the fuel is cut from that torque down. Between it and the map the fuel follows the
    /// line from zero fuel there to the map's lightest row: steeper than the map's slope.
    ThrottleOpen {
        /// The friction's share of the closed-throttle motoring torque.
        drag_share: f64,
    },
}

impl Overrun {
    /// The factor on `T_0` that gives the drag torque with the fuel cut.
    pub fn drag_share(self) -> f64 {
        match self {
            Overrun::ThrottleClosed => 1.0,
            Overrun::ThrottleOpen { drag_share } => drag_share,
        }
    }
}

/// The zero-fuel torque at one speed node by the Willans line through the map's rows
/// `(t1, m1)` and `(t2, m2)`, N·m; `None` when the line does not reach zero fuel below zero
/// torque (no positive slope, or a crossing at or above zero) or reaches it absurdly low
/// (below `floor`).
fn willans_zero_fuel(t1: f64, m1: f64, t2: f64, m2: f64, floor: f64) -> Option<f64> {
    let slope = (m2 - m1) / (t2 - t1);
    if slope.is_nan() || slope <= 0.0 {
        return None;
    }
    let t0 = t1 - m1 / slope;
    (t0 < -1e-9 && t0 >= floor).then_some(t0)
}

impl Engine {
    /// Builds the engine, extending the map down to zero torque where it starts above it.
    pub fn new(map: EngineMap, spec: EngineSpec) -> Result<Self> {
        let name = spec.name.clone();
        let max_torque = Table1::new(
            &format!("{name} full-load torque"),
            spec.max_torque.0,
            spec.max_torque.1,
            OutOfRange::Clamp,
        )?;
        let table = Table1::new(
            &format!("{name} closed-throttle torque"),
            spec.min_torque.0,
            spec.min_torque.1,
            OutOfRange::Clamp,
        )?;
        let share = spec.overrun.drag_share();
        if !(share > 0.0 && share <= 1.0) {
            return Err(Error::Parameter {
                name: "open_throttle_drag_share".into(),
                value: share,
                problem: "must be in (0, 1]: the friction's share of the motoring torque".into(),
            });
        }
        let (nw, nt) = (map.speed.len(), map.torque.len());
        if map.fuel.len() != nw * nt {
            return Err(Error::Table {
                table: format!("{name} fuel map"),
                problem: format!(
                    "{nw} speeds × {nt} torques need {} values, found {}",
                    nw * nt,
                    map.fuel.len()
                ),
            });
        }
        if let Some(i) = map.fuel.iter().position(|&f| f.is_nan() || f < 0.0) {
            return Err(Error::Table {
                table: format!("{name} fuel map"),
                problem: format!(
                    "value {i} (speed {} rad/s, torque {} N·m) is {}; fuel rates must be finite and ≥ 0",
                    map.speed.get(i / nt).copied().unwrap_or(f64::NAN),
                    map.torque.get(i % nt).copied().unwrap_or(f64::NAN),
                    map.fuel[i]
                ),
            });
        }
        if let Some(i) = table.values().iter().position(|&t| t > 0.0) {
            return Err(Error::Table {
                table: table.name().into(),
                problem: format!(
                    "node {i} is {} N·m; the closed-throttle torque must be ≤ 0",
                    table.values()[i]
                ),
            });
        }
        // The zero-fuel torque, then the drag with the fuel cut. From the map it is taken on
        // a speed axis 16 times finer than the map's, each node from the map's rows
        // interpolated at its speed, so that between the map's speeds the line to zero fuel
        // stays the continuation of the map's first segment (a table on the map's own nodes
        // would interpolate the cut torque and the zero-torque fuel separately, and their
        // ratio falls up to 3 % below the map's slope between SI95's nodes).
        let mut from_map = 0;
        let min_torque = match spec.zero_fuel {
            ZeroFuelTorque::ClosedThrottleTable if share == 1.0 => table,
            ZeroFuelTorque::ClosedThrottleTable => Table1::new(
                &format!("{name} drag torque with the fuel cut"),
                table.axis().nodes().to_vec(),
                table.values().iter().map(|t| t * share).collect(),
                OutOfRange::Clamp,
            )?,
            ZeroFuelTorque::Map => {
                const FINER: usize = 16;
                // The map's two lightest rows over speed, interpolated as the map is.
                let row = |j: usize| {
                    Table1::new(
                        &format!("{name} fuel map row {j}"),
                        map.speed.clone(),
                        (0..nw).map(|i| map.fuel[i * nt + j]).collect(),
                        OutOfRange::Clamp,
                    )
                };
                let rows = if nt >= 2 {
                    Some((row(0)?, row(1)?))
                } else {
                    None
                };
                let mut speeds = Vec::with_capacity((nw.max(1) - 1) * FINER + 1);
                for i in 0..nw {
                    speeds.push(map.speed[i]);
                    if i + 1 < nw {
                        let (w0, w1) = (map.speed[i], map.speed[i + 1]);
                        speeds.extend((1..FINER).map(|k| w0 + (w1 - w0) * k as f64 / FINER as f64));
                    }
                }
                let drag = speeds
                    .iter()
                    .map(|&w| {
                        let by_map = rows.as_ref().and_then(|(r1, r2)| {
                            willans_zero_fuel(
                                map.torque[0],
                                r1.eval(w),
                                map.torque[1],
                                r2.eval(w),
                                -max_torque.eval(w).abs(),
                            )
                        });
                        from_map += usize::from(by_map.is_some());
                        by_map.unwrap_or_else(|| table.eval(w).min(0.0)) * share
                    })
                    .collect();
                Table1::new(
                    &format!("{name} zero-fuel torque"),
                    speeds,
                    drag,
                    OutOfRange::Clamp,
                )?
            }
        };
        let (torque, fuel, emissions) = if map.torque.first().is_some_and(|&t| t > 0.0) {
            if nt < 2 {
                return Err(Error::Table {
                    table: format!("{name} fuel map"),
                    problem: "needs at least two torque rows to extend it to zero torque".into(),
                });
            }
            let (t1, t2) = (map.torque[0], map.torque[1]);
            let mut torque = Vec::with_capacity(nt + 1);
            torque.push(0.0);
            torque.extend_from_slice(&map.torque);
            let extend = |z: &[f64], willans_floor: bool| -> Vec<f64> {
                let mut out = Vec::with_capacity(nw * (nt + 1));
                for i in 0..nw {
                    let (m1, m2) = (z[i * nt], z[i * nt + 1]);
                    let willans = m1 - t1 * (m2 - m1) / (t2 - t1);
                    let z0 = if willans_floor {
                        let ct = min_torque.eval(map.speed[i]).abs();
                        willans.max(m1 * ct / (ct + t1))
                    } else {
                        willans.clamp(0.0, m1)
                    };
                    out.push(z0.max(0.0));
                    out.extend_from_slice(&z[i * nt..(i + 1) * nt]);
                }
                out
            };
            let fuel = extend(&map.fuel, true);
            let emissions = map
                .emissions
                .as_ref()
                .map(|[hc, co, nox]| [extend(hc, false), extend(co, false), extend(nox, false)]);
            (torque, fuel, emissions)
        } else {
            (map.torque.clone(), map.fuel.clone(), map.emissions.clone())
        };
        let fuel_table = Table2::new(
            &format!("{name} fuel map"),
            map.speed.clone(),
            torque.clone(),
            fuel,
            OutOfRange::Clamp,
        )?;
        let emissions = match emissions {
            Some([hc, co, nox]) => {
                let t = |what: &str, z: Vec<f64>| {
                    Table2::new(
                        &format!("{name} {what} map"),
                        map.speed.clone(),
                        torque.clone(),
                        z,
                        OutOfRange::Clamp,
                    )
                };
                Some(Emissions {
                    hc: t("HC", hc)?,
                    co: t("CO", co)?,
                    nox: t("NOx", nox)?,
                })
            }
            None => None,
        };
        let max_speed = max_torque.axis().max().min(fuel_table.x_axis().max());
        let engine = Engine {
            name,
            fuel: fuel_table,
            max_torque,
            min_torque,
            zero_fuel: spec.zero_fuel,
            zero_fuel_from_map: from_map,
            overrun: spec.overrun,
            idle_speed: spec.idle_speed,
            max_speed,
            fuel_cut_speed: spec.fuel_cut_speed,
            fuel_cut_rule: FuelCutRule::default(),
            emission_weights: EmissionWeights::default(),
            lhv_j_per_kg: spec.lhv_j_per_kg,
            fuel_density_kg_m3: spec.fuel_density_kg_m3,
            emissions,
        };
        engine.validate()?;
        Ok(engine)
    }

    fn validate(&self) -> Result<()> {
        let check = |name: &str, v: f64, ok: bool, problem: &str| {
            if ok && v.is_finite() {
                Ok(())
            } else {
                Err(Error::Parameter {
                    name: name.into(),
                    value: v,
                    problem: problem.into(),
                })
            }
        };
        check(
            "idle_speed_radps",
            self.idle_speed,
            self.idle_speed > 0.0 && self.idle_speed < self.max_speed,
            "idle speed must be positive and below the engine's highest speed",
        )?;
        check(
            "fuel_cut_speed_radps",
            self.fuel_cut_speed,
            self.fuel_cut_speed >= 0.0,
            "must be ≥ 0",
        )?;
        check(
            "lhv_j_per_kg",
            self.lhv_j_per_kg,
            self.lhv_j_per_kg > 0.0,
            "must be positive",
        )?;
        check(
            "fuel_density_kg_m3",
            self.fuel_density_kg_m3,
            self.fuel_density_kg_m3 > 0.0,
            "must be positive",
        )
    }

    /// Fuel rate, kg/s, at speed `w` (rad/s) and torque `t` (N·m), where the fuel may be
    /// cut (`cut`) or not: the step plant's rule ([`emsopt_controller::step::fuel_rate`])
    /// on the map cut at `w`, with this engine's cut-off rule and closed-throttle torque.
    pub fn fuel_rate(&self, w: f64, t: f64, cut: bool) -> f64 {
        let t_cut = self
            .fuel_cut_rule
            .threshold(self.min_torque.eval(w).min(0.0));
        emsopt_controller::step::fuel_rate(&AtSpeed { engine: self, w }, cut, t_cut, t)
    }

    /// The cost map `ṁ_fuel + Σ w_i·ṁ_i` on the fuel map's grid, kg/s, when a pollutant is
    /// priced (`None`: the cost is the fuel). An error when a weight is not valid or is set
    /// for an engine without pollutant maps.
    pub fn cost_map(&self) -> Result<Option<Table2>> {
        let w = self.emission_weights;
        w.validate()?;
        if !w.any() {
            return Ok(None);
        }
        let Some(e) = &self.emissions else {
            let (name, value) = ["hc", "co", "nox"]
                .into_iter()
                .zip(w.as_array())
                .find(|&(_, v)| v != 0.0)
                .unwrap_or(("hc", 0.0));
            return Err(Error::Parameter {
                name: name.into(),
                value,
                problem: format!(
                    "engine '{}' has no HC/CO/NOx maps to price: use an engine whose map carries them (bundled: SI41, SI63) or set the weights to 0",
                    self.name
                ),
            });
        };
        let [wh, wc, wn] = w.as_array();
        let z: Vec<f64> = self
            .fuel
            .values()
            .iter()
            .zip(e.hc.values())
            .zip(e.co.values())
            .zip(e.nox.values())
            .map(|(((f, h), c), n)| f + wh * h + wc * c + wn * n)
            .collect();
        Table2::new(
            &format!("{} cost map", self.name),
            self.fuel.x_axis().nodes().to_vec(),
            self.fuel.y_axis().nodes().to_vec(),
            z,
            self.fuel.policy(),
        )
        .map(Some)
    }

    /// Fuel-rate cut of the map at speed `w`: one value per torque node of
    /// `self.fuel.y_axis()`.
    pub fn fuel_cut(&self, w: f64, out: &mut [f64]) {
        self.fuel.cut_at_x(w, out);
    }
}

/// The fuel map at one speed, as a curve over torque.
struct AtSpeed<'a> {
    engine: &'a Engine,
    w: f64,
}

impl emsopt_controller::table::Curve for AtSpeed<'_> {
    fn at(&self, t: f64) -> f64 {
        self.engine.fuel.eval(self.w, t)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A small engine with a Willans-line map: ṁ = (a + b·T)·ω/ω0 above 10 N·m.
    pub fn toy_engine() -> Engine {
        let speed = vec![50.0, 150.0, 300.0, 600.0];
        let torque = vec![10.0, 50.0, 100.0, 150.0];
        let fuel = speed
            .iter()
            .flat_map(|&w| torque.iter().map(move |&t| (2e-5 + 1e-6 * t) * w / 100.0))
            .collect();
        Engine::new(
            EngineMap {
                speed: speed.clone(),
                torque,
                fuel,
                emissions: None,
            },
            EngineSpec {
                name: "toy".into(),
                max_torque: (speed.clone(), vec![120.0, 140.0, 150.0, 140.0]),
                min_torque: (speed, vec![-5.0, -10.0, -20.0, -40.0]),
                idle_speed: 85.0,
                fuel_cut_speed: 110.0,
                lhv_j_per_kg: 42.6e6,
                fuel_density_kg_m3: 749.0,
                zero_fuel: ZeroFuelTorque::ClosedThrottleTable,
                overrun: Overrun::ThrottleClosed,
            },
        )
        .unwrap()
    }

    #[test]
    fn extension_follows_the_willans_line() {
        let e = toy_engine();
        assert_eq!(e.fuel.y_axis().nodes()[0], 0.0);
        for w in [50.0, 150.0, 300.0] {
            let want = 2e-5 * w / 100.0;
            assert!((e.fuel_rate(w, 0.0, false) - want).abs() < 1e-15);
            assert!((e.fuel_rate(w, 5.0, false) - (2e-5 + 5e-6) * w / 100.0).abs() < 1e-15);
        }
        assert_eq!(
            e.fuel_rate(150.0, -3.0, false),
            e.fuel_rate(150.0, 0.0, false)
        );
    }

    /// With the fuel cut allowed, the engine is fuelled on the Willans line between its
    /// closed-throttle torque (−10 N·m at 150 rad/s: zero fuel) and zero torque (the map's
    /// ṁ(0)); at or below the closed-throttle torque the fuel is cut. The first revision's
    /// rule cuts it at any torque ≤ 0.
    #[test]
    fn fuel_is_cut_only_at_the_closed_throttle_torque() {
        let e = toy_engine();
        let m0 = e.fuel_rate(150.0, 0.0, true);
        assert!(m0 > 0.0);
        assert_eq!(e.fuel_rate(150.0, -10.0, true), 0.0);
        assert_eq!(e.fuel_rate(150.0, -25.0, true), 0.0);
        assert!((e.fuel_rate(150.0, -3.0, true) - 0.7 * m0).abs() < 1e-18);
        assert!(
            (e.fuel_rate(150.0, -1e-9, true) - m0).abs() < 1e-9 * m0,
            "continuous at 0"
        );
        assert!(
            (e.fuel_rate(150.0, -10.0 + 1e-9, true)).abs() < 1e-9 * m0,
            "continuous at T_min"
        );
        let old = Engine {
            fuel_cut_rule: FuelCutRule::NonPositiveTorque,
            ..e.clone()
        };
        assert_eq!(old.fuel_rate(150.0, -3.0, true), 0.0);
        assert_eq!(old.fuel_rate(150.0, 0.0, true), 0.0);
        assert_eq!(
            old.fuel_rate(150.0, 5.0, true),
            e.fuel_rate(150.0, 5.0, true)
        );
    }

    #[test]
    fn padded_low_rows_use_the_closed_throttle_line() {
        // Constant BSFC rows: the Willans line would pass through zero fuel at zero torque.
        let speed = vec![100.0, 200.0];
        let torque = vec![10.0, 20.0];
        let fuel = vec![1e-4, 2e-4, 2e-4, 4e-4];
        let e = Engine::new(
            EngineMap {
                speed: speed.clone(),
                torque,
                fuel,
                emissions: None,
            },
            EngineSpec {
                name: "pad".into(),
                max_torque: (speed.clone(), vec![30.0, 30.0]),
                min_torque: (speed, vec![-10.0, -10.0]),
                idle_speed: 110.0,
                fuel_cut_speed: 120.0,
                lhv_j_per_kg: 42.6e6,
                fuel_density_kg_m3: 749.0,
                zero_fuel: ZeroFuelTorque::ClosedThrottleTable,
                overrun: Overrun::ThrottleClosed,
            },
        )
        .unwrap();
        assert!((e.fuel.node(0, 0) - 0.5e-4).abs() < 1e-15);
    }

    #[test]
    fn rejects_negative_fuel_and_positive_drag() {
        let mk = |fuel: Vec<f64>, ct: f64| {
            Engine::new(
                EngineMap {
                    speed: vec![100.0, 200.0],
                    torque: vec![0.0, 20.0],
                    fuel,
                    emissions: None,
                },
                EngineSpec {
                    name: "bad".into(),
                    max_torque: (vec![100.0, 200.0], vec![30.0, 30.0]),
                    min_torque: (vec![100.0, 200.0], vec![ct, ct]),
                    idle_speed: 110.0,
                    fuel_cut_speed: 120.0,
                    lhv_j_per_kg: 42.6e6,
                    fuel_density_kg_m3: 749.0,
                    zero_fuel: ZeroFuelTorque::ClosedThrottleTable,
                    overrun: Overrun::ThrottleClosed,
                },
            )
        };
        assert!(mk(vec![1e-4, -2e-4, 2e-4, 4e-4], -1.0).is_err());
        assert!(mk(vec![1e-4, f64::NAN, 2e-4, 4e-4], -1.0).is_err());
        assert!(mk(vec![1e-4, 2e-4, 2e-4, 4e-4], 1.0).is_err());
        assert!(mk(vec![1e-4, 2e-4, 2e-4, 4e-4], -1.0).is_ok());
    }
}
