//! Case study 1, battery only: one control, the alternator current.
//!
//! - [`plant`]: the net at one step (`SingleNet::evaluate`: a control's flows or the limit it
//!   breaks; `SingleSearchNet`, the same arithmetic for the search);
//! - [`search`]: the step's minimisation of the Hamiltonian (`minimise_single`);
//! - [`strategies`]: BL1, PMP and RT1, each a `SingleController`.

pub mod plant;
pub mod search;
pub mod strategies;

pub use plant::*;
pub use search::*;
pub use strategies::*;
