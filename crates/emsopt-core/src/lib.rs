//! emsopt-core: the model of a car's 14 V power net and the energy-management methods
//! over it. No I/O; the per-step code allocates nothing.
//!
//! Read from the bottom up:
//!
//! - data: [`table`] (look-up tables), [`cycle`] (drive cycles);
//! - components: [`vehicle`], [`gearbox`], [`engine`], [`alternator`], [`battery`],
//!   [`loads`], [`supercap`] (its figures validated);
//! - the cycle through the powertrain, computed once: [`drive`] (and [`driver`], distance
//!   cycles to time);
//! - the shared machinery of the methods: [`shooting`] (the co-state searches),
//!   [`envelope`] (the fuel-versus-ΔSOC envelope OPTI1 aims with), [`dp_layers`] (the
//!   backward sweep of DP tables and their look-ups), [`dp_stop`] (start-stop's engine state
//!   in the DPs' grids), [`simulate`] (a run's books),
//!   [`strategy`] (`Strategy` = `Method` × `Case`), [`progress`] (how far long work has got),
//!   [`cpu`] (which build of the hot loops runs: baseline or AVX2, the same bits);
//! - one folder per storage structure: [`case1`] (battery only: the net over a drive, its
//!   simulation, OPTI1, DP1, the rate-limited and the polarised DP) and [`case2`] (battery
//!   and supercapacitor: the dual net, its simulation, OPTI2, DP2). Each starts with the
//!   controller crate's module of the same name, re-exported, so that `case1::Rt1` and
//!   `case1::opti::solve_opti1` sit side by side. No shared module imports a case's folder
//!   but for the step types the controller crate defines;
//! - the strategies of a study: [`study`] (the [`study::Solve`] trait each case's strategy
//!   types implement, the [`study::Context`] they run on, a run of either case), the one
//!   module besides [`cpu`] that names both cases.
//!
//! What a controller in the car runs lives in the no_std `emsopt-controller` crate and is
//! re-exported here as it is: [`case`], [`case1`] and [`case2`] (each case's net at one step,
//! its search and its strategies BL, PMP, RT), [`flows`], [`hamiltonian`], [`minimiser`],
//! [`lambda_control`], [`law`], [`powertrain`], [`start_stop`], [`step`].

pub mod alternator;
pub mod battery;
pub mod cpu;
pub mod cycle;
pub mod dp_layers;
pub mod dp_stop;
pub mod drive;
pub mod driver;
pub mod engine;
pub mod envelope;
pub mod error;
pub mod gearbox;
pub mod loads;
pub mod progress;
pub mod shooting;
pub mod simulate;
pub mod strategy;
pub mod study;
pub mod supercap;
pub mod table;
pub mod vehicle;

pub mod case1;
pub mod case2;

/// The speed machinery behind one door: the controller crate's kernel (the chunked search,
/// the search nets, the lane width) and the search cache a drive's passes share. Not
/// documented API.
#[doc(hidden)]
pub mod kernel {
    pub use crate::case1::single::{TorqueFactorCache, SEARCH_CACHE_BUDGET_BYTES};
    pub use emsopt_controller::kernel::*;
}

pub use emsopt_controller::{
    case, flows, hamiltonian, lambda_control, law, minimiser, powertrain, start_stop, step,
};
pub use error::{Error, Result};
