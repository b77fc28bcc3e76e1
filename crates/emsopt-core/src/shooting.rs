//! Shooting on a scalar co-state: find `x` with `r(x) = 0` for a residual that increases
//! with `x` (ΔSOC as a function of the equivalence factor), by expanding a bracket and
//! then the Illinois variant of regula falsi.
//!
//! With discrete controls `r` is a step function and may jump over zero. Then the bracket
//! shrinks onto the jump and both sides are returned; the caller picks one.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// Settings of the search.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShootingSettings {
    /// First bracket `[lo, hi]`.
    pub initial_bracket: [f64; 2],
    /// Accept `|r| ≤ tolerance`.
    pub tolerance: f64,
    /// Most residual evaluations.
    pub max_evaluations: usize,
}

/// One evaluated point.
#[derive(Clone, Debug, PartialEq)]
pub struct Shot<T> {
    /// Argument.
    pub x: f64,
    /// Residual.
    pub residual: f64,
    /// What the evaluation produced.
    pub payload: T,
}

/// The outcome of a search.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome<T> {
    /// `|r(x)| ≤ tolerance`.
    Converged(Shot<T>),
    /// `r` jumps over zero between two arguments closer than floating point resolves
    /// (relative 1e-12): the last point below zero and the first above.
    Jump {
        /// Residual < 0.
        below: Shot<T>,
        /// Residual > 0.
        above: Shot<T>,
    },
}

/// Result of [`shoot`].
#[derive(Clone, Debug, PartialEq)]
pub struct Shooting<T> {
    /// Converged or jump.
    pub outcome: Outcome<T>,
    /// Residual evaluations used.
    pub evaluations: usize,
}

/// Finds the zero of an increasing `f`. Errors if no bracket is found within
/// `max_evaluations` or the residual is not finite.
pub fn shoot<T>(
    settings: &ShootingSettings,
    f: impl Fn(f64) -> Result<(f64, T)>,
) -> Result<Shooting<T>> {
    shoot_safeguarded(settings, 1.0, 1e-12, f)
}

/// [`shoot`] with a bisection step whenever one step shrank the bracket to more than
/// `ratio` of its width (`ratio` = 1: never), for residuals that jump, and a jump
/// reported once the bracket is narrower than `jump_width` relative to its ends.
pub fn shoot_safeguarded<T>(
    settings: &ShootingSettings,
    ratio: f64,
    jump_width: f64,
    f: impl Fn(f64) -> Result<(f64, T)>,
) -> Result<Shooting<T>> {
    let tol = settings.tolerance;
    let [mut lo, mut hi] = settings.initial_bracket;
    let valid = lo.is_finite() && hi.is_finite() && lo < hi && tol > 0.0;
    if !valid {
        return Err(Error::Shooting(format!(
            "need a finite bracket lo < hi and a positive tolerance, got [{lo}, {hi}] and {tol}"
        )));
    }
    let eval = |x: f64| -> Result<Shot<T>> {
        let (r, payload) = f(x)?;
        if !r.is_finite() {
            return Err(Error::Shooting(format!("residual at x = {x} is {r}")));
        }
        Ok(Shot {
            x,
            residual: r,
            payload,
        })
    };
    let done = |s: Shot<T>, n: usize| Shooting {
        outcome: Outcome::Converged(s),
        evaluations: n,
    };
    // The better of two shots when both meet the tolerance: smaller |r|, then smaller x.
    let pick = |a: Shot<T>, b: Shot<T>| {
        if b.residual.abs() < a.residual.abs() {
            b
        } else {
            a
        }
    };
    let (mut a, mut b) = (eval(lo)?, eval(hi)?);
    let mut n = 2usize;
    match (a.residual.abs() <= tol, b.residual.abs() <= tol) {
        (true, true) => return Ok(done(pick(a, b), n)),
        (true, false) => return Ok(done(a, n)),
        (false, true) => return Ok(done(b, n)),
        _ => {}
    }
    // Expand until the residual changes sign, doubling the width each time.
    while a.residual.signum() == b.residual.signum() {
        if n >= settings.max_evaluations {
            return Err(Error::Shooting(format!(
                "no sign change of the residual in [{lo}, {hi}] after {n} evaluations (residual {:+.3e} .. {:+.3e}); \
                 the state cannot be sustained in this range: check the component sizes or widen the initial bracket",
                a.residual, b.residual
            )));
        }
        let w = hi - lo;
        n += 1;
        if a.residual > 0.0 {
            hi = lo;
            lo -= 2.0 * w;
            b = a;
            a = eval(lo)?;
            if a.residual.abs() <= tol {
                return Ok(done(a, n));
            }
        } else {
            lo = hi;
            hi += 2.0 * w;
            a = b;
            b = eval(hi)?;
            if b.residual.abs() <= tol {
                return Ok(done(b, n));
            }
        }
    }
    // Illinois: regula falsi, halving the weight of an end that stays twice in a row;
    // optionally safeguarded by bisection (a residual that jumps, as discrete controls make
    // it, stalls regula falsi).
    let (mut fa, mut fb) = (a.residual, b.residual);
    let mut side = 0i8;
    let mut bisect = false;
    while n < settings.max_evaluations {
        let width = (b.x - a.x).abs();
        if width <= jump_width * a.x.abs().max(b.x.abs()).max(1e-300) {
            return Ok(Shooting {
                outcome: Outcome::Jump { below: a, above: b },
                evaluations: n,
            });
        }
        let mut x = if bisect {
            0.5 * (a.x + b.x)
        } else {
            (a.x * fb - b.x * fa) / (fb - fa)
        };
        if !(x > a.x && x < b.x) {
            x = 0.5 * (a.x + b.x);
        }
        let c = eval(x)?;
        n += 1;
        if c.residual.abs() <= tol {
            return Ok(done(c, n));
        }
        if c.residual < 0.0 {
            fa = c.residual;
            a = c;
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        } else {
            fb = c.residual;
            b = c;
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        }
        bisect = (b.x - a.x).abs() > ratio * width;
    }
    Err(Error::Shooting(format!(
        "no convergence in {n} evaluations: residual {:+.3e} at x = {} and {:+.3e} at x = {}",
        a.residual, a.x, b.residual, b.x
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(lo: f64, hi: f64) -> ShootingSettings {
        ShootingSettings {
            initial_bracket: [lo, hi],
            tolerance: 1e-10,
            max_evaluations: 200,
        }
    }

    #[test]
    fn finds_a_root_outside_the_first_bracket() {
        let r = shoot(&s(0.0, 1.0), |x| Ok(((x - 7.3).powi(3) + (x - 7.3), ()))).unwrap();
        match r.outcome {
            Outcome::Converged(c) => assert!((c.x - 7.3).abs() < 1e-8),
            _ => panic!(),
        }
        let r = shoot(&s(0.0, 1.0), |x| Ok((x + 4.0, ()))).unwrap();
        assert!(matches!(r.outcome, Outcome::Converged(c) if (c.x + 4.0).abs() < 1e-9));
    }

    #[test]
    fn reports_a_jump() {
        let r = shoot(&s(0.0, 10.0), |x| Ok((if x < 3.3 { -1.0 } else { 2.0 }, x))).unwrap();
        match r.outcome {
            Outcome::Jump { below, above } => {
                assert!(below.x < 3.3 && above.x >= 3.3 && above.x - below.x < 1e-9);
                assert_eq!(below.residual, -1.0);
            }
            _ => panic!(),
        }
    }

    #[test]
    fn no_bracket_is_an_error() {
        let mut st = s(0.0, 1.0);
        st.max_evaluations = 10;
        assert!(shoot(&st, |_| Ok((-1.0, ()))).is_err());
        assert!(shoot(&s(1.0, 0.0), |x| Ok((x, ()))).is_err());
    }
}
