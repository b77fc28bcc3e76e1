//! Strategies for case study 1 (BL1, PMP, RT1): `emsopt_controller::strategy`'s, so the
//! library's runs and the controller in the car decide with the same code.

pub use emsopt_controller::strategy::{Bl1, Controller1, Decision1, Pmp1, Rt1};
