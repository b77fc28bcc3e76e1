//! Case study 1, battery only: one control, the alternator current.
//!
//! What a controller in the car runs is `emsopt_controller::case1`'s, re-exported here as it
//! is (the net at one step `SingleNet`, its search `minimise_single`, BL1, PMP and RT1); the
//! offline side over a whole drive is this folder's:
//!
//! - [`single`]: the structure over a drive (`Single`: the drive, the battery, the loads,
//!   each step's plant);
//! - [`simulate`]: the closed loop of a `SingleController` over it, its record and books;
//! - [`opti`]: OPTI1, the PMP optimum (envelope passes, then shooting on s1);
//! - [`dp`]: DP1 over SOC, the global reference; [`dp_rate`] with the alternator current as
//!   a state under a rate limit; [`dp_polarised`] over SOC and the battery's polarisation;
//! - the strategies of a study ([`crate::study::Solve`]), one file each: [`bl1`]
//!   (`Bl1Strategy`), [`opti`] (`Opti1Strategy`), [`rt1`] (`Rt1Strategy`), [`dp`]
//!   (`Dp1Strategy`, whichever of DP1's forms the model needs).

pub use emsopt_controller::case1::*;

pub mod bl1;
pub mod dp;
pub mod dp_polarised;
pub mod dp_rate;
pub mod opti;
pub mod rt1;
pub mod simulate;
pub mod single;
