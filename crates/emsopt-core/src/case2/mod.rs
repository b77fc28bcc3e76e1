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
//! - [`dp`]: DP2 over SOC × U_c, the global reference.

pub use emsopt_controller::case2::*;

pub mod dp;
pub mod dual;
pub mod opti;
pub mod simulate;
