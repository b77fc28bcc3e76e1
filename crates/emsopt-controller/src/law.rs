//! The causal co-state laws of RT1 and RT2: PI loops on the storage states turned into
//! co-states. The library's `Rt1`/`Rt2` and the C ABI both run these.

use crate::lambda_control::{LambdaControl, PiGains};

/// RT1's law: `s̃1` from the PI loop on SOC, `λ̃1 = −s̃1·U_oc(SOC_sp)·Q_bat`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rt1Law {
    /// The PI loop on SOC.
    pub control: LambdaControl,
    /// `U_oc(SOC_sp)·Q_bat`, J, turning s̃ into λ̃.
    pub lambda_scale: f64,
}

impl Rt1Law {
    /// The law for set point `soc_sp` and `U_oc(SOC_sp)·Q = u_oc·capacity_as`.
    pub fn new(gains: PiGains, soc_sp: f64, u_oc: f64, capacity_as: f64) -> Self {
        Rt1Law {
            control: LambdaControl::new(gains, soc_sp),
            lambda_scale: u_oc * capacity_as,
        }
    }

    /// `(s̃1, λ̃1)` at measured SOC (fraction).
    #[inline]
    pub fn costate(&self, soc: f64) -> (f64, f64) {
        let s = self.control.estimate(soc);
        (
            s,
            crate::hamiltonian::lambda_from_s(s, 1.0, self.lambda_scale),
        )
    }

    /// Integrates the SOC error over a step of `dt` s.
    #[inline]
    pub fn advance(&mut self, soc: f64, dt: f64) {
        self.control.advance(soc, dt);
    }

    /// Back to the initial state.
    pub fn reset(&mut self) {
        self.control.reset();
    }
}

/// RT2's law: one PI loop on SOC for λ1, one on the supercapacitor state SOC_sc for λ2,
/// `λ̃2 = −s̃2·U_c(0)·C_sc`, with optional one-sided reserve and ceiling terms on s̃2:
///
/// `s̃2 = s0 + K_p·e + K_i·∫e dτ + K_r·max(0, SOC_sc,r − SOC_sc) − K_c·max(0, SOC_sc − SOC_sc,c)`,
///
/// so that a soft loop, which leaves the refilling to the braking phases, still refills
/// while fuelled once the supercapacitor falls below the energy the next eSC burst needs,
/// and stops taking even free braking energy once it is above its ceiling.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rt2Law {
    /// Loop on the battery SOC (s1).
    pub battery: LambdaControl,
    /// Loop on SOC_sc (s2).
    pub supercap: LambdaControl,
    /// The reserve term on s2 (`gain` 0: off).
    pub reserve: ReserveTerm,
    /// The ceiling term on s2 (`gain` 0: off).
    pub ceiling: CeilingTerm,
    /// `U_oc(SOC_sp)·Q_bat`, J.
    pub scale1: f64,
    /// `U_c(0)·C_sc`, J/V.
    pub scale2: f64,
}

/// The reserve term `K_r·max(0, SOC_sc,r − SOC_sc)` of RT2's supercapacitor loop.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ReserveTerm {
    /// SOC_sc,r, the state below which the term acts, fraction of the usable band.
    pub soc_sc: f64,
    /// K_r, per unit of SOC_sc.
    pub gain: f64,
}

impl ReserveTerm {
    /// The term's share of s̃2 at measured SOC_sc.
    #[inline]
    pub fn estimate(&self, soc_sc: f64) -> f64 {
        self.gain * (self.soc_sc - soc_sc).max(0.0)
    }
}

/// The ceiling term `−K_c·max(0, SOC_sc − SOC_sc,c)` of RT2's supercapacitor loop.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CeilingTerm {
    /// SOC_sc,c, the state above which the term acts, fraction of the usable band.
    pub soc_sc: f64,
    /// K_c, per unit of SOC_sc.
    pub gain: f64,
}

impl CeilingTerm {
    /// The term's share of s̃2 at measured SOC_sc (≤ 0).
    #[inline]
    pub fn estimate(&self, soc_sc: f64) -> f64 {
        -self.gain * (soc_sc - self.soc_sc).max(0.0)
    }
}

/// What [`Rt2Law::costates`] gives: the equivalence factors and co-states.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CostatesEstimate {
    /// s̃1, –.
    pub s1: f64,
    /// s̃2, –.
    pub s2: f64,
    /// λ̃1, J.
    pub lambda1: f64,
    /// λ̃2, J/V.
    pub lambda2: f64,
}

impl Rt2Law {
    /// `(s̃1, s̃2, λ̃1, λ̃2)` at measured SOC and SOC_sc (fractions).
    #[inline]
    pub fn costates(&self, soc: f64, soc_sc: f64) -> CostatesEstimate {
        let s1 = self.battery.estimate(soc);
        let s2 = self.supercap.estimate(soc_sc)
            + self.reserve.estimate(soc_sc)
            + self.ceiling.estimate(soc_sc);
        CostatesEstimate {
            s1,
            s2,
            lambda1: -s1 * self.scale1,
            lambda2: -s2 * self.scale2,
        }
    }

    /// Integrates both errors over a step of `dt` s.
    #[inline]
    pub fn advance(&mut self, soc: f64, soc_sc: f64, dt: f64) {
        self.battery.advance(soc, dt);
        self.supercap.advance(soc_sc, dt);
    }

    /// Back to the initial state.
    pub fn reset(&mut self) {
        self.battery.reset();
        self.supercap.reset();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reserve_acts_only_below_its_state() {
        let r = ReserveTerm {
            soc_sc: 0.6,
            gain: 5.0,
        };
        assert_eq!(r.estimate(0.6), 0.0);
        assert_eq!(r.estimate(0.9), 0.0);
        assert!((r.estimate(0.4) - 1.0).abs() < 1e-12);
        let g = PiGains {
            s0: 2.0,
            kp: 0.0,
            ki: 0.0,
        };
        let law = Rt2Law {
            battery: LambdaControl::new(g, 0.8),
            supercap: LambdaControl::new(g, 0.5),
            reserve: r,
            ceiling: CeilingTerm::default(),
            scale1: 1.0,
            scale2: 10.0,
        };
        let e = law.costates(0.8, 0.4);
        assert!((e.s2 - 3.0).abs() < 1e-12);
        assert!((e.lambda2 + 30.0).abs() < 1e-12);
        assert_eq!(law.costates(0.8, 0.7).s2, 2.0);
    }

    #[test]
    fn ceiling_acts_only_above_its_state() {
        let c = CeilingTerm {
            soc_sc: 0.6,
            gain: 50.0,
        };
        assert_eq!(c.estimate(0.6), 0.0);
        assert_eq!(c.estimate(0.3), 0.0);
        assert!((c.estimate(0.62) + 1.0).abs() < 1e-12);
        let g = PiGains {
            s0: 2.0,
            kp: 0.0,
            ki: 0.0,
        };
        let law = Rt2Law {
            battery: LambdaControl::new(g, 0.8),
            supercap: LambdaControl::new(g, 0.5),
            reserve: ReserveTerm::default(),
            ceiling: c,
            scale1: 1.0,
            scale2: 10.0,
        };
        // 4 % above the ceiling: s2 = 2 − 50·0.04 = 0, the supercapacitor's energy worthless.
        assert!(law.costates(0.8, 0.64).s2.abs() < 1e-12);
        assert_eq!(law.costates(0.8, 0.5).s2, 2.0);
    }
}
