//! The λ-control law (spec (47)): a PI estimate of the co-state from the state error,
//!
//! `s̃(t) = s0 + K_p·(x_sp − x(t)) + K_i·∫₀ᵗ (x_sp − x) dτ`,
//!
//! written on the dimensionless equivalence factor `s` rather than on λ itself. For the
//! battery `λ̃1 = −s̃1·U_oc(SOC_sp)·Q_bat`, so this is exactly (47) with
//! `λ0 = −s0·U_oc·Q`, `K_p,λ = −K_p·U_oc·Q`, `K_i,λ = −K_i·U_oc·Q`; gains on `s` keep their
//! meaning when the battery is resized, which is what a size sweep needs.
//! Causal: the estimate at step k uses the state measured at k and the errors before it.

#[cfg(feature = "serde")]
use serde::{Deserialize, Serialize};

/// Gains of one λ-control loop.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct PiGains {
    /// Initial guess s0, –.
    pub s0: f64,
    /// Proportional gain K_p, per unit of state (SOC as a fraction).
    pub kp: f64,
    /// Integral gain K_i, per unit of state and second.
    pub ki: f64,
}

/// The running loop: gains, set point and the integral of the error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LambdaControl {
    /// Gains.
    pub gains: PiGains,
    /// Set point x_sp.
    pub set_point: f64,
    integral: f64,
}

impl LambdaControl {
    /// A loop with zero integral.
    pub fn new(gains: PiGains, set_point: f64) -> Self {
        LambdaControl {
            gains,
            set_point,
            integral: 0.0,
        }
    }

    /// `s̃` at measured state `x`, before the step.
    #[inline]
    pub fn estimate(&self, x: f64) -> f64 {
        let g = self.gains;
        g.s0 + g.kp * (self.set_point - x) + g.ki * self.integral
    }

    /// Integrates the error over a step of `dt` seconds at measured state `x`.
    #[inline]
    pub fn advance(&mut self, x: f64, dt: f64) {
        self.integral += (self.set_point - x) * dt;
    }

    /// Clears the integral.
    pub fn reset(&mut self) {
        self.integral = 0.0;
    }

    /// `∫(x_sp − x) dt`, the loop's one piece of state (saved and restored with
    /// [`LambdaControl::with_integral`]).
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// The loop with its integral set to `integral`, as [`LambdaControl::integral`] gave it.
    pub fn with_integral(self, integral: f64) -> Self {
        LambdaControl { integral, ..self }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pi_law() {
        let mut c = LambdaControl::new(
            PiGains {
                s0: 2.5,
                kp: 10.0,
                ki: 0.5,
            },
            0.8,
        );
        assert_eq!(c.estimate(0.8), 2.5);
        assert!((c.estimate(0.79) - 2.6).abs() < 1e-12);
        c.advance(0.79, 2.0);
        assert!((c.estimate(0.8) - (2.5 + 0.5 * 0.02)).abs() < 1e-12);
        c.reset();
        assert_eq!(c.estimate(0.8), 2.5);
    }
}
