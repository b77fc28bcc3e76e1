//! The lead-acid battery: open-circuit voltage and resistances versus SOC, capacity,
//! limits, charge acceptance and coulombic efficiency (spec (1)(2), section 2).
//!
//! `dSOC/dt = −I_bat / Q_bat` discharging and `−η_coul·I_bat / Q_bat` charging,
//! `U_bat = U_oc(SOC) − R(SOC)·I_bat − U_p`, with `I_bat > 0` discharging, `R = R_dis` when
//! discharging and `R_chg` when charging, and `U_p` the voltage across the optional
//! polarisation branch (an RC pair, [`Polarisation`]; `U_p = 0` without); a charge current is
//! bounded by the dynamic charge acceptance, `−I_bat ≤ k_acc(SOC)·Q_nom`.

use crate::error::{Error, Result};
use crate::table::Table1;
pub use emsopt_controller::battery::{
    source_current, BatteryAt, BatteryLimits, BatteryRef, BranchStep, Polarisation,
    PolarisationState, PolarisationStep, RcBranch, BRANCHES,
};

/// A battery.
#[derive(Clone, Debug, PartialEq)]
pub struct Battery {
    /// Name, for outputs.
    pub name: String,
    /// `U_oc(SOC)`, V, SOC as a fraction.
    pub ocv: Table1,
    /// `R_dis(SOC)`, Ω.
    pub r_dis: Table1,
    /// `R_chg(SOC)`, Ω.
    pub r_chg: Table1,
    /// Capacity Q_bat, A·s.
    pub capacity_as: f64,
    /// Lowest SOC allowed, fraction.
    pub soc_min: f64,
    /// Highest SOC allowed, fraction.
    pub soc_max: f64,
    /// Lowest current (strongest charge, negative), A.
    pub current_min_a: f64,
    /// Highest current (strongest discharge), A.
    pub current_max_a: f64,
    /// Static charge acceptance `k_acc(SOC)`, A per Ah of capacity (≥ 0), SOC as a fraction
    /// (`None`: no static cap; on a regulated bus the regulator and the polarisation bound
    /// the charge).
    pub charge_acceptance: Option<Table1>,
    /// Coulombic efficiency of charging η_coul, (0, 1].
    pub charge_efficiency: f64,
    /// The polarisation branch (`None`: `U_bat = U_oc − R·I`, the paper's control model).
    pub polarisation: Option<Polarisation>,
}

/// Current drawn from a battery at `b` for a terminal power `p` (W, discharge > 0),
/// `I = (U_oc − √(U_oc² − 4·R·P)) / (2·R)`; `None` above `U_oc²/(4R)`.
pub fn current_for_power(b: &BatteryAt, p: f64) -> Option<f64> {
    let r = if p > 0.0 { b.r_dis } else { b.r_chg };
    let disc = b.u_oc * b.u_oc - 4.0 * r * p;
    if disc < 0.0 {
        None
    } else if r == 0.0 {
        Some(p / b.u_oc)
    } else {
        Some((b.u_oc - disc.sqrt()) / (2.0 * r))
    }
}

impl Battery {
    /// Checks the tables and limits.
    pub fn validate(&self) -> Result<()> {
        let p = |name: &str, value: f64, problem: &str| {
            Err(Error::Parameter {
                name: name.into(),
                value,
                problem: problem.into(),
            })
        };
        if !(self.capacity_as.is_finite() && self.capacity_as > 0.0) {
            return p("capacity_as", self.capacity_as, "must be positive");
        }
        let soc_ok = (0.0..1.0).contains(&self.soc_min)
            && self.soc_min < self.soc_max
            && self.soc_max <= 1.0;
        if !soc_ok {
            return p(
                "soc_min / soc_max",
                self.soc_min,
                "need 0 ≤ soc_min < soc_max ≤ 1",
            );
        }
        let current_ok = self.current_min_a.is_finite()
            && self.current_max_a.is_finite()
            && self.current_min_a <= 0.0
            && self.current_max_a >= 0.0;
        if !current_ok {
            return p(
                "current_min_a / current_max_a",
                self.current_min_a,
                "need current_min_a ≤ 0 ≤ current_max_a (charge is negative)",
            );
        }
        if !(self.charge_efficiency > 0.0 && self.charge_efficiency <= 1.0) {
            return p(
                "coulombic_efficiency",
                self.charge_efficiency,
                "must be in (0, 1]: the share of a charge that is stored",
            );
        }
        if let Some(acc) = &self.charge_acceptance {
            if let Some(i) = acc.values().iter().position(|&v| v.is_nan() || v < 0.0) {
                return Err(Error::Table {
                    table: acc.name().into(),
                    problem: format!(
                        "value {i} is {} A/Ah; a charge acceptance must be ≥ 0",
                        acc.values()[i]
                    ),
                });
            }
        }
        for (j, b) in self
            .polarisation
            .iter()
            .flat_map(|p| p.branches.iter())
            .enumerate()
        {
            for (name, v) in [
                ("r_charge_ohm", b.r_charge_ohm),
                ("r_discharge_ohm", b.r_discharge_ohm),
            ] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(Error::Parameter {
                        name: format!("polarisation branch {j} {name}"),
                        value: v,
                        problem: "must be a finite resistance ≥ 0, Ω".into(),
                    });
                }
            }
            if !(b.tau_s.is_finite() && b.tau_s > 0.0) {
                return Err(Error::Parameter {
                    name: format!("polarisation branch {j} tau_s"),
                    value: b.tau_s,
                    problem: "must be a finite time constant > 0, s".into(),
                });
            }
        }
        for t in [&self.ocv, &self.r_dis, &self.r_chg] {
            if let Some(i) = t.values().iter().position(|&v| v <= 0.0) {
                return Err(Error::Table {
                    table: t.name().into(),
                    problem: format!("value {i} is {}; must be positive", t.values()[i]),
                });
            }
        }
        Ok(())
    }

    /// The figures at `soc`, without polarisation.
    #[inline]
    pub fn at(&self, soc: f64) -> BatteryAt {
        self.as_ref().at(soc)
    }

    /// The figures at `soc` with the polarisation at `u_p` (V, per branch) over a step of
    /// `dt_s` ([`BatteryAt::polarised`]; [`Battery::at`] without polarisation).
    #[inline]
    pub fn at_state(&self, soc: f64, u_p: PolarisationState, dt_s: f64) -> BatteryAt {
        let b = self.at(soc);
        match &self.polarisation {
            Some(p) => b.polarised(p, u_p, dt_s),
            None => b,
        }
    }

    /// The figures for a step of `dt_s` from state `(soc, u_p)` on a bus regulated inside
    /// `[bus_min_v, bus_max_v]` (V; −∞, +∞: no edge): [`Battery::at_state`], then
    /// [`BatteryAt::regulated`]. What every plant of a drive and the controller on its own
    /// evaluate.
    #[inline]
    pub fn at_step(
        &self,
        soc: f64,
        u_p: PolarisationState,
        dt_s: f64,
        bus_min_v: f64,
        bus_max_v: f64,
    ) -> BatteryAt {
        self.at_state(soc, u_p, dt_s)
            .regulated(bus_min_v, bus_max_v)
    }

    /// Capacity and limits.
    #[inline]
    pub fn limits(&self) -> BatteryLimits {
        BatteryLimits {
            capacity_as: self.capacity_as,
            soc_min: self.soc_min,
            soc_max: self.soc_max,
            current_min_a: self.current_min_a,
            current_max_a: self.current_max_a,
            charge_efficiency: self.charge_efficiency,
        }
    }

    /// The battery's tables on borrowed data, as the controller evaluates them.
    #[inline]
    pub fn as_ref(&self) -> BatteryRef<'_> {
        BatteryRef {
            ocv: self.ocv.as_ref(),
            r_dis: self.r_dis.as_ref(),
            r_chg: self.r_chg.as_ref(),
            acceptance: self.charge_acceptance.as_ref().map(Table1::as_ref),
            capacity_as: self.capacity_as,
        }
    }

    /// A copy resized to `capacity_as`, A·s, resistances scaled by old/new capacity
    /// (parallel strings of the same cells); the charge acceptance, per Ah, scales with it.
    pub fn with_capacity(&self, capacity_as: f64) -> Battery {
        let f = self.capacity_as / capacity_as;
        Battery {
            r_dis: self.r_dis.scaled(f),
            r_chg: self.r_chg.scaled(f),
            capacity_as,
            polarisation: self.polarisation.map(|p| Polarisation {
                branches: p.branches.map(|b| RcBranch {
                    r_charge_ohm: b.r_charge_ohm * f,
                    r_discharge_ohm: b.r_discharge_ohm * f,
                    ..b
                }),
            }),
            ..self.clone()
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::table::OutOfRange;

    pub fn toy_battery() -> Battery {
        let soc = vec![0.0, 0.5, 1.0];
        Battery {
            name: "toy".into(),
            ocv: Table1::new(
                "ocv",
                soc.clone(),
                vec![11.8, 12.4, 12.9],
                OutOfRange::Clamp,
            )
            .unwrap(),
            r_dis: Table1::new(
                "rd",
                soc.clone(),
                vec![0.02, 0.01, 0.012],
                OutOfRange::Clamp,
            )
            .unwrap(),
            r_chg: Table1::new(
                "rc",
                soc.clone(),
                vec![0.015, 0.012, 0.02],
                OutOfRange::Clamp,
            )
            .unwrap(),
            capacity_as: 70.0 * 3600.0,
            soc_min: 0.3,
            soc_max: 0.95,
            current_min_a: -150.0,
            current_max_a: 300.0,
            charge_acceptance: Some(
                Table1::new("acc", soc, vec![1.0, 0.6, 0.1], OutOfRange::Clamp).unwrap(),
            ),
            charge_efficiency: 0.9,
            polarisation: None,
        }
    }

    #[test]
    fn power_and_current_agree() {
        let b = toy_battery().at(0.8);
        for p in [-1500.0, -10.0, 0.0, 10.0, 2000.0] {
            let i = current_for_power(&b, p).unwrap();
            assert!((b.voltage(i) * i - p).abs() < 1e-9, "{p}");
        }
        let r = b.r_dis;
        assert!(current_for_power(&b, b.u_oc * b.u_oc / (4.0 * r) * 1.001).is_none());
    }

    #[test]
    fn resize_scales_resistance() {
        let b = toy_battery();
        let big = b.with_capacity(140.0 * 3600.0);
        assert!((big.at(0.5).r_dis - 0.005).abs() < 1e-15);
        assert_eq!(big.at(0.5).u_oc, b.at(0.5).u_oc);
        // 0.6 A/Ah at 50 % SOC: 42 A for 70 Ah, 84 A for 140 Ah.
        assert!((b.at(0.5).charge_limit_a - 42.0).abs() < 1e-12);
        assert!((big.at(0.5).charge_limit_a - 84.0).abs() < 1e-12);
        assert!(big.validate().is_ok());
    }
}
