//! emsopt-core: the model of a car's 14 V power net and the energy-management methods
//! over it. No I/O; the per-step code allocates nothing.
//!
//! Read from the bottom up:
//!
//! - data: [`table`] (look-up tables), [`cycle`] (drive cycles);
//! - components: [`vehicle`], [`gearbox`], [`engine`], [`alternator`], [`battery`],
//!   [`loads`], [`supercap`] (its figures validated);
//! - the cycle through the powertrain, computed once: [`drive`];
//! - the electric structures over a drive: [`single`] (single storage, case study 1) and
//!   [`dual`] (dual storage, case study 2), whose steps are [`case1`]'s and [`case2`]'s nets;
//! - the strategies as a type: [`strategy`] (`Strategy` = `Method` × `Case`);
//! - the methods: [`shooting`], [`envelope`] and [`opti`] (OPTI1 and OPTI2), [`dp`] (DP1 and DP2,
//!   backward dynamic programming) and [`dp_rate`] (DP1 with the alternator current as a
//!   state, under a rate limit);
//! - the closed loop and its books: [`simulate`]; how far long work has got: [`progress`];
//!   which build of the hot loops runs (baseline or AVX2, the same bits): [`cpu`].
//!
//! What a controller in the car runs lives in the no_std `emsopt-controller` crate and is
//! re-exported here as it is: [`case`], [`case1`] and [`case2`] (each case's net at one step,
//! its search and its strategies BL, PMP, RT), [`flows`], [`hamiltonian`], [`minimiser`],
//! [`lambda_control`], [`law`], [`powertrain`], [`step`].

pub mod alternator;
pub mod battery;
pub mod cpu;
pub mod cycle;
pub mod dp;
pub mod dp_layers;
pub mod dp_polarised;
pub mod dp_rate;
pub mod drive;
pub mod driver;
pub mod dual;
pub mod engine;
pub mod envelope;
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
