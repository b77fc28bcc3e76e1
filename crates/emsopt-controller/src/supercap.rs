//! The supercapacitor (spec (3)(4)) and the one-way DC/DC converter (spec (5)(16)).
//!
//! `dU_c/dt = −I_sc / C_sc` with `I_sc > 0` discharging; over a step of constant current
//! `U_c` moves exactly by `−I_sc·Δt/C_sc`, and the terminal voltage is taken at the step's
//! mid-point, `U_sc = Ū_c − R_sc·I_sc` with `Ū_c = U_c − I_sc·Δt/(2·C_sc)`, so that the
//! energy the terminals deliver, `U_sc·I_sc·Δt`, is exactly the stored energy's fall
//! `½·C·(U_c² − U_c,next²)` less the ohmic loss `R_sc·I_sc²·Δt`. The DC/DC takes power from the battery bus and delivers
//! `P_DC,o = η_DC·P_DC,i` to the supercapacitor side, `0 ≤ I_DC,o ≤ I_DC,o,max`.

use crate::BadFigure;
#[cfg(feature = "serde")]
use serde::{Deserialize, Serialize};

/// A supercapacitor module.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct Supercap {
    /// Capacitance C_sc, F (Maxwell BMOD0500 P016: 500 F).
    pub capacitance_f: f64,
    /// Internal resistance R_sc, Ω (BMOD0500 P016: 2.1 mΩ).
    pub resistance_ohm: f64,
    /// Lower end of the operating band U_c,min, V, above the battery voltage (assumed).
    pub voltage_min_v: f64,
    /// Upper end of the operating band U_c,max, V (the module's rated 16 V; the paper's band
    /// tops out at 16.2 V).
    pub voltage_max_v: f64,
    /// Hard lower limit, V: below it the eSC cannot be fed (assumed).
    pub hard_min_v: f64,
    /// Hard upper limit, V: the module's rated 16 V (BMOD0500 P016 datasheet; its absolute
    /// maximum is 17 V for 1 s). The paper's band top, 16.2 V, is an option: set both this
    /// and `voltage_max_v` to 16.2.
    pub hard_max_v: f64,
    /// Discharge current limit, A (BMOD0500: 2000 A peak for 1 s; assumed continuous).
    pub current_max_a: f64,
    /// How far U_c must stay above the highest battery voltage of a step, V (assumed): a
    /// one-way boost converter from the battery bus cannot hold its output below its input.
    pub battery_margin_v: f64,
}

impl Default for Supercap {
    fn default() -> Self {
        Supercap {
            capacitance_f: 500.0,
            resistance_ohm: 0.0021,
            voltage_min_v: 13.5,
            voltage_max_v: 16.0,
            hard_min_v: 13.0,
            hard_max_v: 16.0,
            current_max_a: 600.0,
            battery_margin_v: 0.1,
        }
    }
}

impl Supercap {
    /// Checks the figures.
    pub fn check(&self) -> Result<(), BadFigure> {
        let bad = |name, value, problem| Err(BadFigure::new(name, value, problem));
        for (n, v) in [
            ("capacitance_f", self.capacitance_f),
            ("voltage_min_v", self.voltage_min_v),
            ("current_max_a", self.current_max_a),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(n, v, "must be positive");
            }
        }
        if !(self.resistance_ohm.is_finite() && self.resistance_ohm >= 0.0) {
            return bad("resistance_ohm", self.resistance_ohm, "must be ≥ 0");
        }
        if !(self.battery_margin_v.is_finite() && self.battery_margin_v >= 0.0) {
            return bad("battery_margin_v", self.battery_margin_v, "must be ≥ 0 V");
        }
        let ordered = self.hard_min_v <= self.voltage_min_v
            && self.voltage_min_v < self.voltage_max_v
            && self.voltage_max_v <= self.hard_max_v;
        if !ordered || !self.hard_max_v.is_finite() || !self.hard_min_v.is_finite() {
            return bad(
                "voltage_*",
                self.voltage_min_v,
                "need hard_min_v ≤ voltage_min_v < voltage_max_v ≤ hard_max_v",
            );
        }
        Ok(())
    }

    /// State of charge of the operating band from the stored energy,
    /// `SOC_sc = (U_c² − U_min²)/(U_max² − U_min²)`: 0 at U_c,min, 1 at U_c,max.
    pub fn soc(&self, u_c: f64) -> f64 {
        let (a, b) = (self.voltage_min_v, self.voltage_max_v);
        (u_c * u_c - a * a) / (b * b - a * a)
    }

    /// Stored energy `½·C·U_c²`, J.
    pub fn energy_j(&self, u_c: f64) -> f64 {
        0.5 * self.capacitance_f * u_c * u_c
    }

    /// The penalty Θ(U_c) of the augmented Hamiltonian (31): squared distance outside the
    /// operating band, V².
    #[inline]
    pub fn penalty(&self, u_c: f64) -> f64 {
        let lo = (self.voltage_min_v - u_c).max(0.0);
        let hi = (u_c - self.voltage_max_v).max(0.0);
        lo * lo + hi * hi
    }

    /// dΘ/dU_c, V.
    #[inline]
    pub fn penalty_slope(&self, u_c: f64) -> f64 {
        -2.0 * (self.voltage_min_v - u_c).max(0.0) + 2.0 * (u_c - self.voltage_max_v).max(0.0)
    }
}

/// The one-way DC/DC converter: `P_DC,i = P_DC,o/η_DC + R_DC·I_DC,o²`. With `R_DC = 0` this
/// is the spec's constant efficiency (5); a conduction resistance makes the marginal cost of
/// charging rise with the current, as in a real converter.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct Dcdc {
    /// Efficiency η_DC = P_out/P_in without conduction loss (CO2MPAS default 0.95).
    pub efficiency: f64,
    /// Conduction resistance R_DC referred to the output current, Ω (assumed).
    pub conduction_resistance_ohm: f64,
    /// Output current limit I_DC,o,max, A (ADVISOR PTC_CONV_Saber_dv: 60 A).
    pub current_max_a: f64,
}

impl Default for Dcdc {
    fn default() -> Self {
        Dcdc {
            efficiency: 0.95,
            conduction_resistance_ohm: 0.01,
            current_max_a: 60.0,
        }
    }
}

impl Dcdc {
    /// Input power for output power `p_out` at output current `i_out`, W.
    #[inline(always)]
    pub fn input_power(&self, p_out: f64, i_out: f64) -> f64 {
        p_out / self.efficiency + self.conduction_resistance_ohm * i_out * i_out
    }

    /// Checks the figures.
    pub fn check(&self) -> Result<(), BadFigure> {
        if !(self.efficiency > 0.0 && self.efficiency <= 1.0) {
            return Err(BadFigure::new(
                "efficiency",
                self.efficiency,
                "must lie in (0, 1]",
            ));
        }
        if !(self.conduction_resistance_ohm.is_finite() && self.conduction_resistance_ohm >= 0.0) {
            return Err(BadFigure::new(
                "conduction_resistance_ohm",
                self.conduction_resistance_ohm,
                "must be ≥ 0",
            ));
        }
        if !(self.current_max_a.is_finite() && self.current_max_a >= 0.0) {
            return Err(BadFigure::new(
                "current_max_a",
                self.current_max_a,
                "must be ≥ 0",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn soc_and_penalty() {
        let s = Supercap::default();
        assert!(s.check().is_ok());
        assert!((s.soc(13.5)).abs() < 1e-12);
        assert!((s.soc(16.0) - 1.0).abs() < 1e-12);
        assert_eq!(s.penalty(15.0), 0.0);
        assert!((s.penalty(16.5) - 0.25).abs() < 1e-12);
        assert!((s.penalty(13.0) - 0.25).abs() < 1e-12);
        for u in [12.9, 13.4, 14.0, 16.1, 16.4] {
            let h = 1e-6;
            let fd = (s.penalty(u + h) - s.penalty(u - h)) / (2.0 * h);
            assert!((fd - s.penalty_slope(u)).abs() < 1e-6, "{u}");
        }
        assert!(Supercap {
            voltage_min_v: 17.0,
            ..Default::default()
        }
        .check()
        .is_err());
    }
}
