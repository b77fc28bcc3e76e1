//! The one error type of `emsopt-core`.
//!
//! Every variant names the quantity, the value and, where it applies, the time, so that
//! the layer above can add the file and line it came from.

use thiserror::Error;

/// Errors of the model and the methods.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum Error {
    /// A look-up table failed validation.
    #[error("table '{table}': {problem}")]
    Table { table: String, problem: String },

    /// A look-up outside the axis of a table whose policy is `error`.
    #[error("table '{table}': {axis} = {value} is outside [{min}, {max}]; widen the table or set its out-of-range policy to 'clamp'")]
    OutOfRange {
        table: String,
        axis: &'static str,
        value: f64,
        min: f64,
        max: f64,
    },

    /// A drive cycle failed validation.
    #[error("drive cycle '{cycle}': {problem}")]
    Cycle { cycle: String, problem: String },

    /// A parameter is outside its physical range.
    #[error("parameter '{name}' = {}: {problem}", Number(*value))]
    Parameter {
        name: String,
        value: f64,
        problem: String,
    },

    /// A setting is missing or clashes with another (not a number out of range).
    #[error("'{name}' {problem}")]
    Setting { name: String, problem: String },
    /// The vehicle cannot follow the cycle at some time, whatever the energy management does.
    #[error("at t = {time_s} s the cycle cannot be followed: {problem}")]
    CycleInfeasible { time_s: f64, problem: String },

    /// A strategy found no admissible control at some time.
    #[error("at t = {time_s} s {} found no admissible control: {problem}", who(.strategy))]
    NoAdmissibleControl {
        time_s: f64,
        /// The strategy, once the study has named it ([`Error::by`]); `None` for a
        /// controller run on its own.
        strategy: Option<crate::strategy::Strategy>,
        problem: String,
        /// Battery SOC at the start of that step, fraction.
        soc: f64,
    },

    /// The shooting method failed to bracket or converge.
    #[error("shooting: {0}")]
    Shooting(String),

    /// A strategy cannot run on this model: a DP whose grid would need a state it does not
    /// carry. The study keeps the other strategies' results.
    #[error("{strategy}: {why}")]
    Refused {
        strategy: crate::strategy::Strategy,
        why: String,
    },

    /// The caller stopped the work ([`crate::progress::Progress::cancelled`]).
    #[error("cancelled by the caller")]
    Cancelled,
}

/// A number as a message shows it: as Rust prints it, but in exponent form where that would
/// be long (1e308 is `1e308`, not 309 digits).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Number(pub f64);

impl core::fmt::Display for Number {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let a = self.0.abs();
        if a.is_finite() && (a >= 1e15 || (a != 0.0 && a < 1e-6)) {
            write!(f, "{:e}", self.0)
        } else {
            write!(f, "{}", self.0)
        }
    }
}

impl Error {
    /// The error with a parameter's name put under `section` (`pulley_ratio` becomes
    /// `alternator.pulley_ratio`): the model names the field of its own struct, the layer
    /// that read it adds where it came from. Other errors are returned as they are.
    pub fn in_section(self, section: &str) -> Error {
        match self {
            Error::Parameter {
                name,
                value,
                problem,
            } => Error::Parameter {
                name: format!("{section}.{name}"),
                value,
                problem,
            },
            Error::Setting { name, problem } => Error::Setting {
                name: format!("{section}.{name}"),
                problem,
            },
            e => e,
        }
    }

    /// The error with the strategy that met it named, where it names none yet (a
    /// simulation knows its controller, not which strategy it serves). Other errors are
    /// returned as they are.
    pub fn by(self, strategy: crate::strategy::Strategy) -> Error {
        match self {
            Error::NoAdmissibleControl {
                time_s,
                strategy: None,
                problem,
                soc,
            } => Error::NoAdmissibleControl {
                time_s,
                strategy: Some(strategy),
                problem,
                soc,
            },
            e => e,
        }
    }
}

/// Who found no admissible control, for [`Error::NoAdmissibleControl`]'s message.
fn who(strategy: &Option<crate::strategy::Strategy>) -> String {
    match strategy {
        Some(s) => format!("strategy {}", s.name()),
        None => "the controller".into(),
    }
}

/// Result with the core error.
pub type Result<T> = std::result::Result<T, Error>;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::strategy::Strategy;

    /// A simulation's error names no strategy; the study names the one it ran, once.
    #[test]
    fn the_study_names_the_strategy_that_found_no_control() {
        let e = Error::NoAdmissibleControl {
            time_s: 33.0,
            strategy: None,
            problem: "the battery is empty".into(),
            soc: 0.4,
        };
        assert_eq!(
            e.to_string(),
            "at t = 33 s the controller found no admissible control: the battery is empty"
        );
        let named = e.by(Strategy::RT2).by(Strategy::BL1);
        assert_eq!(
            named.to_string(),
            "at t = 33 s strategy RT2 found no admissible control: the battery is empty"
        );
        let other = Error::Shooting("no bracket".into()).by(Strategy::OPTI1);
        assert_eq!(other.to_string(), "shooting: no bracket");
    }
}
