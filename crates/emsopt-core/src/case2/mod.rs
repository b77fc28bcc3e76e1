//! Case study 2, battery and supercapacitor behind a one-way DC/DC: two controls, the
//! alternator and the DC/DC currents.
//!
//! What a controller in the car runs is `emsopt_controller::case2`'s, re-exported here as it
//! is (the net at one step `DualNet`, its search, BL2, PMP2 and RT2); the offline side over
//! a whole drive is this folder's:
//!
//! - [`dual`]: the structure over a drive (`Dual`);
//! - [`simulate`]: the closed loop of a `DualController` over it, its record and books;
//! - [`opti`]: OPTI2, the PMP optimum (s1 for ΔSOC, s2 piecewise for U_c);
//! - [`dp`]: DP2 over SOC × U_c, the global reference;
//! - the strategies of a study ([`crate::study::Solve`]), one file each: [`bl2`]
//!   (`Bl2Strategy`), [`opti`] (`Opti2Strategy`), [`rt2`] (`Rt2Strategy`), [`dp`]
//!   (`Dp2Strategy`).

pub use emsopt_controller::case2::*;

pub mod bl2;
pub mod dp;
pub mod dual;
pub mod opti;
pub mod rt2;
pub mod simulate;
