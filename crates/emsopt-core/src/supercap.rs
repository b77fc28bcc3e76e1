//! The supercapacitor and the one-way DC/DC converter: `emsopt_controller::supercap`'s
//! figures (the controller in the car runs on them), validated here into
//! [`crate::Error`]s.

use crate::error::{Error, Result};
pub use emsopt_controller::supercap::{Dcdc, Supercap};
use emsopt_controller::BadFigure;

/// Checks a component's figures, naming the bad field (the layer that knows where the
/// figures came from adds the section: [`Error::in_section`]).
pub trait Validate {
    /// `Ok` when every figure is in range.
    fn validate(&self) -> Result<()>;
}

fn named(b: BadFigure) -> Error {
    Error::Parameter {
        name: b.name.into(),
        value: b.value,
        problem: b.problem.into(),
    }
}

impl Validate for Supercap {
    fn validate(&self) -> Result<()> {
        self.check().map_err(named)
    }
}

impl Validate for Dcdc {
    fn validate(&self) -> Result<()> {
        self.check().map_err(named)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_the_field_and_a_section_can_be_added() {
        let e = Dcdc {
            efficiency: 1.2,
            ..Dcdc::default()
        }
        .validate()
        .unwrap_err();
        assert!(e.to_string().contains("'efficiency'"), "{e}");
        let e = e.in_section("dcdc");
        assert!(e.to_string().contains("'dcdc.efficiency'"), "{e}");
        let e = Supercap {
            capacitance_f: -1.0,
            ..Supercap::default()
        }
        .validate()
        .unwrap_err();
        assert!(e.to_string().contains("'capacitance_f'"), "{e}");
        assert!(Supercap::default().validate().is_ok() && Dcdc::default().validate().is_ok());
    }
}
