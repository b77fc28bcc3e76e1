//! emsopt-core: the model of a car's 14 V power net and the energy-management methods
//! over it. No I/O; the per-step code allocates nothing.
//!
//! Read from the bottom up:
//!
//! - data: [`table`] (look-up tables), [`cycle`] (drive cycles);
//! - components: [`vehicle`], [`gearbox`], [`engine`], [`alternator`], [`battery`],
//!   [`loads`];
//! - the cycle through the powertrain, computed once: [`drive`];
//! - the electric structures over a drive: [`single`] (case study 1), [`dual`] with
//!   [`supercap`] (case study 2);
//! - the problem: [`hamiltonian`]; the methods: [`shooting`], and [`minimiser`] and
//!   [`lambda_control`];
//! - the strategies: [`strategy`] (BL1, PMP, RT1), [`strategy2`] (BL2, PMP2, RT2) and
//!   [`opti`] (OPTI1 and OPTI2 by shooting);
//!
//! What a controller in the car runs (a step's limits and map cuts, both plants at one
//! step, the searches, the λ-control loops, the strategies) lives in the no_std
//! `emsopt-controller` crate; the modules above re-export it and add the drive-wide parts.
//! - the global references: [`dp`] (DP1 and DP2, backward dynamic programming) and
//!   [`dp_rate`] (DP1 with the alternator current as a state, under a rate limit);
//! - the closed loop and its books: [`simulate`]; how far long work has got: [`progress`].

pub mod alternator;
pub mod battery;
pub mod cycle;
pub mod dp;
pub mod dp_rate;
pub mod drive;
pub mod dual;
pub mod engine;
pub mod error;
pub mod gearbox;
pub mod loads;
pub mod opti;
pub mod progress;
pub mod shooting;
pub mod simulate;
pub mod single;
pub mod strategy;
pub mod supercap;
pub mod table;
pub mod vehicle;

pub use emsopt_controller::{
    case, case1, case2, flows, hamiltonian, lambda_control, law, minimiser, powertrain, step,
};
pub use error::{Error, Result};
