//! emsopt-controller: the step-wise part of emsopt's energy management that runs in a car:
//! `#![no_std]`, no allocator, nothing but arithmetic on the caller's data.
//!
//! - [`case`]: the two case studies (battery only; battery and supercapacitor);
//! - [`table`]: linear interpolation on borrowed axes and values (every emsopt table's
//!   kernel), maps cut at one speed;
//! - [`step`]: one step of a drive (speeds, torque demand, limits, map cuts) and the
//!   chain from alternator current to engine torque;
//! - [`powertrain`]: the powertrain's tables, borrowed: a step's limits and map cuts from
//!   its speeds (of a cycle or measured);
//! - [`battery`]: the battery's figures at one SOC, its limits;
//! - [`single`]: case study 1's plant at one step: flows of a control or the limit it
//!   breaks, the admissible interval;
//! - [`supercap`]: the supercapacitor and the one-way DC/DC converter;
//! - [`dual`]: case study 2's plant at one step: flows of a control pair or the limit
//!   it breaks, the admissible DC/DC range, the co-state dynamics;
//! - [`search`]: the step-wise minimisations of the Hamiltonians over a grid;
//! - [`strategy`], [`strategy2`]: the strategies that decide a step's controls (BL1, PMP,
//!   RT1; BL2, PMP2, RT2), each a `Controller1`/`Controller2`;
//! - [`lambda_control`]: the PI law estimating an equivalence factor from a state error;
//! - [`law`]: RT1's and RT2's co-state laws built on it;
//! - [`hamiltonian`]: the Hamiltonians' arithmetic and `λ ↔ s`;
//! - [`minimiser`]: exhaustive search over a grid of candidate controls (1-D or 2-D),
//!   golden-section refinement;
//!
//! `emsopt-core` runs every strategy through these modules, and the C ABI and the FMU
//! step them: there is one implementation. One `unsafe` block, in [`table`]'s even-axis
//! segment index, turns a float already clamped into range into an index.

#![no_std]
#![deny(unsafe_code)]

pub mod battery;
pub mod case;
pub mod dual;
pub mod hamiltonian;
pub mod lambda_control;
pub mod law;
pub mod minimiser;
pub mod powertrain;
pub mod search;
pub mod single;
pub mod step;
pub mod strategy;
pub mod strategy2;
pub mod supercap;
pub mod table;

/// A figure or measurement out of its range: which, its value, what it must be.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BadFigure {
    /// The field's name.
    pub name: &'static str,
    /// Its value.
    pub value: f64,
    /// What it must be.
    pub problem: &'static str,
    /// The bound it broke, in the field's unit, when there is one.
    pub limit: Option<f64>,
}

impl BadFigure {
    /// `name` = `value`: `problem`.
    pub const fn new(name: &'static str, value: f64, problem: &'static str) -> Self {
        BadFigure {
            name,
            value,
            problem,
            limit: None,
        }
    }

    /// The same, naming the bound broken.
    pub const fn with_limit(self, limit: f64) -> Self {
        BadFigure {
            limit: Some(limit),
            ..self
        }
    }
}
