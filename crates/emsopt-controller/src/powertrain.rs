//! The powertrain as one step sees it, on borrowed tables: what follows from the engine
//! speed, gear and clutch before any control is chosen (alternator speed, torque limits,
//! fuel cut-off, alternator limit and drag, the maps cut at the step's speeds), for a step
//! of a drive built from a cycle and for a step measured in the car alike.

use crate::step::{Clutch, DriveStep, FuelCutRule, Measured, StepView};
use crate::table::Cut;
use crate::table::{Table1Ref, Table2Ref};
use crate::BadFigure;

/// Longest step a measurement may describe, s ([`PowertrainRef::measured_step`]).
pub const MAX_STEP_S: f64 = 10.0;
/// Margin on the engine's speed and full-load limits before a measurement is refused as
/// impossible, fraction.
pub const LIMIT_MARGIN: f64 = 0.05;

/// The powertrain's tables and figures, borrowed (from owned tables or from flash).
#[derive(Clone, Copy, Debug)]
pub struct PowertrainRef<'a> {
    /// Fuel map `ṁ_fuel(ω_ice [rad/s], T_ice [N·m])`, kg/s.
    pub fuel: Table2Ref<'a>,
    /// Full-load torque `T_ice,max(ω)`, N·m.
    pub max_torque: Table1Ref<'a>,
    /// Closed-throttle torque `T_ice,min(ω)`, N·m.
    pub min_torque: Table1Ref<'a>,
    /// Lowest engine speed at which the fuel may be cut, rad/s.
    pub fuel_cut_speed: f64,
    /// Which torques let the fuel be cut.
    pub fuel_cut_rule: FuelCutRule,
    /// Lower heating value Q_lhv, J/kg.
    pub lhv_j_per_kg: f64,
    /// Alternator efficiency `η(ω_alt [rad/s], I [A])`.
    pub alt_efficiency: Table2Ref<'a>,
    /// Alternator current limit `I_alt,max(ω_alt)`, A.
    pub alt_max_current: Table1Ref<'a>,
    /// Alternator no-load drag power `P_drag(ω_alt)`, W.
    pub alt_drag: Table1Ref<'a>,
    /// The output voltage at which `alt_efficiency` holds, V.
    pub alt_map_voltage_v: f64,
    /// Largest rate of rise of the alternator current, A/s (+∞: none): the regulator's
    /// load-response control (a fall is free).
    pub alt_rate_limit_a_per_s: f64,
    /// Pulley ratio ρ = ω_alt/ω_ice.
    pub pulley_ratio: f64,
    /// Gear ratios, gear 1 first.
    pub ratios: &'a [f64],
    /// Final drive ratio.
    pub final_drive: f64,
    /// Gearbox efficiency η_gb.
    pub gearbox_efficiency: f64,
    /// Wheel radius, m.
    pub wheel_radius_m: f64,
}

impl<'a> PowertrainRef<'a> {
    /// Step `s` with its map cuts (from [`PowertrainRef::cut_maps`]) on this powertrain's
    /// axes: what the plant at one step reads.
    #[inline]
    pub fn view<'b>(
        &self,
        s: &'b DriveStep,
        fuel_cut: &'b [f64],
        eta_cut: &'b [f64],
    ) -> StepView<'b>
    where
        'a: 'b,
    {
        StepView {
            step: s,
            fuel: Cut {
                axis: self.fuel.y,
                values: fuel_cut,
            },
            cost: None,
            emissions: None,
            eta: Cut {
                axis: self.alt_efficiency.y,
                values: eta_cut,
            },
            lhv: self.lhv_j_per_kg,
            rho: self.pulley_ratio,
            u_alt_map: self.alt_map_voltage_v,
        }
    }

    /// Overall ratio `R(k) = i_k·i_final` of gear `k ≥ 1`.
    #[inline]
    pub fn overall(&self, gear: u8) -> f64 {
        self.ratios[usize::from(gear) - 1] * self.final_drive
    }

    /// Number of gears.
    pub fn gears(&self) -> usize {
        self.ratios.len()
    }

    /// `s` with the quantities that follow from its engine speed, gear and clutch filled
    /// in: alternator speed `ω_alt = ρ·ω_ice`, gearbox efficiency, torque limits (the
    /// closed-throttle torque held ≤ 0), whether the fuel may be cut (clutch closed, in
    /// gear, at or above the cut-off speed) and below which torque, the alternator's
    /// current limit and drag.
    #[inline]
    pub fn complete(&self, s: DriveStep) -> DriveStep {
        let omega_alt = self.pulley_ratio * s.omega_ice;
        let t_ice_min = self.min_torque.eval(s.omega_ice).min(0.0);
        DriveStep {
            omega_alt,
            eta_gb: self.gearbox_efficiency,
            t_ice_min,
            t_fuel_cut: self.fuel_cut_rule.threshold(t_ice_min),
            t_ice_max: self.max_torque.eval(s.omega_ice),
            fuel_cut: s.clutch == Clutch::Closed
                && s.gear > 0
                && s.omega_ice >= self.fuel_cut_speed,
            i_alt_max: self.alt_max_current.eval(omega_alt),
            p_alt_drag_w: self.alt_drag.eval(omega_alt),
            alt_step_a: self.alt_rate_limit_a_per_s * s.dt_s,
            ..s
        }
    }

    /// The fuel map cut at the step's engine speed (one value per torque node) and the
    /// alternator map cut at its alternator speed (one value per current node).
    #[inline]
    pub fn cut_maps(&self, s: &DriveStep, fuel_cut: &mut [f64], eta_cut: &mut [f64]) {
        self.fuel.cut_at_x(s.omega_ice, fuel_cut);
        self.alt_efficiency.cut_at_x(s.omega_alt, eta_cut);
    }

    /// The step of a measurement, by the same derivations as a step of a cycle
    /// ([`PowertrainRef::complete`]). The gearbox input speed is the engine's with the
    /// clutch closed, else the wheels' through the gear. Errors name the measurement
    /// that is not finite or out of range.
    pub fn measured_step(&self, m: &Measured) -> Result<DriveStep, BadFigure> {
        let bad = BadFigure::new;
        for (name, v) in [
            ("dt_s", m.dt_s),
            ("vehicle_speed_mps", m.speed_mps),
            ("engine_speed_radps", m.omega_ice),
            ("primary_shaft_torque_nm", m.t_ps),
            ("aux_current_a", m.i_aux),
            ("aux_power_w", m.p_aux_w),
            ("esc_current_a", m.i_esc),
            ("esc_power_w", m.p_esc_w),
        ] {
            if !v.is_finite() {
                return Err(bad(name, v, "must be finite"));
            }
        }
        if m.dt_s <= 0.0 {
            return Err(bad("dt_s", m.dt_s, "must be > 0 s"));
        }
        if m.dt_s > MAX_STEP_S {
            return Err(bad(
                "dt_s",
                m.dt_s,
                "longer than a step of the quasi-static model may be (s)",
            )
            .with_limit(MAX_STEP_S));
        }
        if m.omega_ice <= 0.0 {
            return Err(bad(
                "engine_speed_radps",
                m.omega_ice,
                "the engine must turn (> 0 rad/s)",
            ));
        }
        let nodes = self.max_torque.x.nodes;
        let omega_max = nodes[nodes.len() - 1];
        if m.omega_ice > omega_max * (1.0 + LIMIT_MARGIN) {
            return Err(bad(
                "engine_speed_radps",
                m.omega_ice,
                "above the engine's maximum speed (its full-load curve's last speed, rad/s) by more than 5 %",
            )
            .with_limit(omega_max));
        }
        if m.gear > 0 {
            // With a gear in, the engine delivers the shaft torque: at most its full load,
            // and a braking demand at most twice its peak torque below its drag (the
            // brakes take the rest; about 1 g in first gear for the default car).
            let full = self.max_torque.eval(m.omega_ice);
            if m.t_ps > full * (1.0 + LIMIT_MARGIN) + 1.0 {
                return Err(bad(
                    "primary_shaft_torque_nm",
                    m.t_ps,
                    "above the engine's full-load torque at this speed (N·m) by more than 5 %",
                )
                .with_limit(full));
            }
            let peak = self.max_torque.y.iter().copied().fold(0.0, f64::max);
            let floor = self.min_torque.eval(m.omega_ice) - 2.0 * peak;
            if m.t_ps < floor {
                return Err(bad(
                    "primary_shaft_torque_nm",
                    m.t_ps,
                    "a braking demand below the closed-throttle torque by more than twice the engine's peak torque (N·m): no car decelerates so",
                )
                .with_limit(floor));
            }
        }
        for (name, v) in [
            ("aux_current_a", m.i_aux),
            ("aux_power_w", m.p_aux_w),
            ("esc_current_a", m.i_esc),
            ("esc_power_w", m.p_esc_w),
        ] {
            if v < 0.0 {
                return Err(bad(name, v, "loads draw, never feed: must be ≥ 0"));
            }
        }
        if usize::from(m.gear) > self.gears() {
            return Err(bad(
                "gear",
                f64::from(m.gear),
                "must be 0 (neutral) .. the number of gears",
            ));
        }
        let omega_in = if m.gear == 0 {
            0.0
        } else if m.clutch == Clutch::Closed {
            m.omega_ice
        } else {
            self.overall(m.gear) * m.speed_mps / self.wheel_radius_m
        };
        Ok(self.complete(DriveStep {
            dt_s: m.dt_s,
            speed_mps: m.speed_mps,
            gear: m.gear,
            clutch: m.clutch,
            omega_ice: m.omega_ice,
            omega_in,
            t_ps: m.t_ps,
            i_aux: m.i_aux,
            p_aux_w: m.p_aux_w,
            i_esc: m.i_esc,
            p_esc_w: m.p_esc_w,
            ..DriveStep::default()
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::{AxisRef, Uniform};

    const W: [f64; 2] = [100.0, 600.0];
    const T: [f64; 3] = [0.0, 50.0, 100.0];
    const FUEL: [f64; 6] = [1e-4, 5e-4, 1e-3, 6e-4, 3e-3, 6e-3];
    const I: [f64; 2] = [0.0, 150.0];
    const ETA: [f64; 4] = [0.5, 0.6, 0.7, 0.65];
    const RATIOS: [f64; 2] = [3.5, 2.0];

    fn axis(nodes: &[f64]) -> AxisRef<'_> {
        let n = nodes.len();
        AxisRef {
            nodes,
            uniform: Some(Uniform::new(
                nodes[0],
                (nodes[n - 1] - nodes[0]) / (n - 1) as f64,
                n,
            )),
        }
    }

    fn curve<'a>(x: &'a [f64], y: &'a [f64]) -> Table1Ref<'a> {
        Table1Ref {
            x: axis(x),
            y,
            clamp: true,
        }
    }

    fn pt() -> PowertrainRef<'static> {
        PowertrainRef {
            fuel: Table2Ref {
                x: axis(&W),
                y: axis(&T),
                z: &FUEL,
                clamp: true,
            },
            max_torque: curve(&W, &[90.0, 140.0]),
            min_torque: curve(&W, &[-10.0, -30.0]),
            fuel_cut_speed: 150.0,
            fuel_cut_rule: FuelCutRule::ClosedThrottle,
            lhv_j_per_kg: 42.6e6,
            alt_efficiency: Table2Ref {
                x: axis(&[250.0, 1500.0]),
                y: axis(&I),
                z: &ETA,
                clamp: true,
            },
            alt_max_current: curve(&[250.0, 1500.0], &[40.0, 140.0]),
            alt_drag: curve(&[250.0, 1500.0], &[100.0, 300.0]),
            alt_map_voltage_v: 14.3,
            alt_rate_limit_a_per_s: f64::INFINITY,
            pulley_ratio: 2.5,
            ratios: &RATIOS,
            final_drive: 4.0,
            gearbox_efficiency: 0.95,
            wheel_radius_m: 0.3,
        }
    }

    fn measured(gear: u8, clutch: Clutch, omega: f64) -> Measured {
        Measured {
            dt_s: 1.0,
            speed_mps: 10.0,
            gear,
            clutch,
            omega_ice: omega,
            t_ps: 20.0,
            i_aux: 30.0,
            p_aux_w: 0.0,
            i_esc: 0.0,
            p_esc_w: 0.0,
        }
    }

    #[test]
    fn a_measured_step_follows_its_speeds() {
        let p = pt();
        let s = p
            .measured_step(&measured(2, Clutch::Closed, 350.0))
            .unwrap();
        assert_eq!(s.omega_alt, 875.0);
        assert_eq!(s.omega_in, 350.0);
        assert!(s.fuel_cut, "closed, in gear, above the cut-off speed");
        assert_eq!(s.t_ice_max, 115.0);
        assert_eq!(s.t_ice_min, -20.0);
        assert_eq!(
            s.t_fuel_cut, -20.0,
            "closed throttle: cut at the drag torque"
        );
        let old = PowertrainRef {
            fuel_cut_rule: FuelCutRule::NonPositiveTorque,
            ..p
        };
        let s_old = old
            .measured_step(&measured(2, Clutch::Closed, 350.0))
            .unwrap();
        assert_eq!(s_old.t_fuel_cut, 0.0, "the old rule cuts at any torque ≤ 0");
        assert_eq!(s.i_alt_max, 90.0);
        assert_eq!(s.p_alt_drag_w, 200.0);
        // Slipping: the gearbox input turns with the wheels, R·v/r = 3.5·4·10/0.3.
        let s = p
            .measured_step(&measured(1, Clutch::Slipping, 100.0))
            .unwrap();
        assert!((s.omega_in - 3.5 * 4.0 * 10.0 / 0.3).abs() < 1e-9);
        assert!(!s.fuel_cut);
        // The cuts interpolate the maps at the step's speeds.
        let (mut fuel, mut eta) = ([0.0; 3], [0.0; 2]);
        p.cut_maps(&s, &mut fuel, &mut eta);
        assert_eq!(fuel, [1e-4, 5e-4, 1e-3]);
        assert_eq!(eta, [0.5, 0.6]);
    }

    #[test]
    fn bad_measurements_are_named() {
        let p = pt();
        let m = measured(2, Clutch::Closed, 350.0);
        let cases = [
            (
                Measured {
                    dt_s: f64::NAN,
                    ..m
                },
                "dt_s",
            ),
            (Measured { dt_s: 0.0, ..m }, "dt_s"),
            (
                Measured {
                    omega_ice: 0.0,
                    ..m
                },
                "engine_speed_radps",
            ),
            (Measured { i_aux: -1.0, ..m }, "aux_current_a"),
            (Measured { p_esc_w: -1.0, ..m }, "esc_power_w"),
            (Measured { gear: 3, ..m }, "gear"),
            (
                Measured {
                    t_ps: f64::INFINITY,
                    ..m
                },
                "primary_shaft_torque_nm",
            ),
        ];
        for (bad, name) in cases {
            assert_eq!(p.measured_step(&bad).unwrap_err().name, name);
        }
    }
}
