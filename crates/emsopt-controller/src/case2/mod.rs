//! Case study 2, battery plus supercapacitor behind a one-way DC/DC converter: two controls,
//! the alternator and the DC/DC currents.
//!
//! - [`plant`]: the net at one step (`DualNet::evaluate`, the admissible DC/DC range, the
//!   co-state dynamics);
//! - [`search`]: the step's 2-D minimisation of the Hamiltonian (`minimise_dual`);
//! - [`strategies`]: BL2, PMP2 and RT2, each a `DualController`.

pub mod plant;
pub mod search;
pub mod strategies;

pub use plant::*;
pub use search::*;
pub use strategies::*;
