//! Strategies for case study 2 (BL2, PMP2, RT2): `emsopt_controller::strategy2`'s, so the
//! library's runs and the controller in the car decide with the same code.

pub use emsopt_controller::strategy2::{
    Bl2, Bl2Settings, Controller2, Decision2, Pmp2, Reserve, Rt2, Rt2Gains,
};
