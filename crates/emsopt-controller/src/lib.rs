//! emsopt-controller: the step-wise part of emsopt's energy management that runs in a car:
//! `#![no_std]`, no allocator, nothing but arithmetic on the caller's data.
//!
//! Shared by both case studies:
//!
//! - [`case`]: the two case studies (battery only; battery and supercapacitor);
//! - [`table`]: linear interpolation on borrowed axes and values (every emsopt table's
//!   kernel), maps cut at one speed;
//! - [`step`]: one step of a drive (speeds, torque demand, limits, map cuts) and the
//!   chain from alternator current to engine torque;
//! - [`powertrain`]: the powertrain's tables, borrowed: a step's limits and map cuts from
//!   its speeds (of a cycle or measured);
//! - [`battery`]: the battery's figures at one SOC, its limits;
//! - [`supercap`]: the supercapacitor and the one-way DC/DC converter;
//! - [`float`]: the square root, the same bits on every target;
//! - [`flows`]: the flows both nets share at a step, the limits an operating point breaks;
//! - [`hamiltonian`]: the Hamiltonians' arithmetic and `λ ↔ s`;
//! - [`minimiser`]: the candidate grid, golden-section refinement, the search grids;
//! - [`lambda_control`]: the PI law estimating an equivalence factor from a state error;
//! - [`law`]: RT1's and RT2's co-state laws built on it;
//! - [`start_stop`]: the engine off at standstill, the cranking event, the stop decision.
//!
//! Per case study, each with its plant at one step, its search and its strategies:
//!
//! - [`case1`]: battery only (BL1, PMP, RT1);
//! - [`case2`]: battery and supercapacitor (BL2, PMP2, RT2).
//!
//! `emsopt-core` runs every strategy through these modules, and the C ABI and the FMU
//! step them: there is one implementation. Four `unsafe` blocks: [`table`]'s even-axis
//! segment index turns a float already clamped into range into an index, its even-axis
//! look-up reads the two values of that segment unchecked, its look-up of a chunk of points
//! does both, and [`float::sqrt`] calls SSE2's square root on x86-64.

#![no_std]
#![deny(unsafe_code)]

pub mod battery;
pub mod case;
pub mod case1;
pub mod case2;
pub mod float;
pub mod flows;
pub mod hamiltonian;
pub mod lambda_control;
pub mod law;
pub mod minimiser;
pub mod powertrain;
pub mod start_stop;
pub mod step;
pub mod supercap;
pub mod table;

/// The speed machinery behind one door: the chunked kernel of the step-wise search and its
/// minimisation, the search nets with their per-step parts hoisted, the torque factors, the
/// 2-D search's alternator scan and the one lane width. Each is held to the plain code's
/// bits by a property test; none of it is documented API, and it may change in any release.
#[doc(hidden)]
pub mod kernel {
    pub use crate::case1::{scan, scan_first_min, SingleSearchNet, TorqueFactors};
    pub use crate::case2::{AltAxis, AltScan, DualSearchNet};
    pub use crate::minimiser::CHUNK;
}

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
