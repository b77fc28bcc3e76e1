//! emsopt's FMI 2.0 co-simulation FMU as data, apart from the code that runs in it:
//!
//! - [`variables`]: the one table of the FMU's variables and value references, read by the
//!   packer and by the `fmi2*` functions of `emsopt-fmu`;
//! - [`package`]: `modelDescription.xml`, the documentation page, and the zip.
//!
//! The `emsopt` binary packs FMUs with this crate alone, so it does not link the FMU's
//! shared library: building `emsopt-fmu` (a cdylib) and running the binary do not rebuild
//! each other.

pub mod assemble;
pub mod package;
pub mod variables;
