//! The battery as the controller sees it: its figures at one SOC, its limits, and its
//! tables on borrowed data (spec (1)(2)).
//!
//! `dSOC/dt = −I_bat / Q_bat`, `U_bat = U_oc(SOC) − R(SOC)·I_bat`, with `I_bat > 0`
//! discharging, `R = R_dis` when discharging and `R_chg` when charging.

use crate::table::Table1Ref;

/// The battery's figures at one SOC: what every candidate control of a step shares.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BatteryAt {
    /// U_oc, V.
    pub u_oc: f64,
    /// R_dis, Ω.
    pub r_dis: f64,
    /// R_chg, Ω.
    pub r_chg: f64,
}

impl BatteryAt {
    /// Resistance for current `i` (discharge > 0).
    #[inline]
    pub fn resistance(&self, i: f64) -> f64 {
        if i > 0.0 {
            self.r_dis
        } else {
            self.r_chg
        }
    }

    /// Terminal voltage `U_oc − R·I`, V.
    #[inline]
    pub fn voltage(&self, i: f64) -> f64 {
        self.u_oc - self.resistance(i) * i
    }
}

/// The battery's capacity and limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BatteryLimits {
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
}

/// A battery's tables on borrowed data.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BatteryRef<'a> {
    /// `U_oc(SOC)`, V.
    pub ocv: Table1Ref<'a>,
    /// `R_dis(SOC)`, Ω.
    pub r_dis: Table1Ref<'a>,
    /// `R_chg(SOC)`, Ω.
    pub r_chg: Table1Ref<'a>,
}

impl BatteryRef<'_> {
    /// The figures at `soc` (fraction).
    #[inline]
    pub fn at(&self, soc: f64) -> BatteryAt {
        BatteryAt {
            u_oc: self.ocv.eval(soc),
            r_dis: self.r_dis.eval(soc),
            r_chg: self.r_chg.eval(soc),
        }
    }
}
