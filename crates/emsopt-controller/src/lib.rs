//! emsopt-controller: the step-wise part of emsopt's energy management that runs in a car:
//! `#![no_std]`, no allocator, nothing but arithmetic on the caller's data.
//!
//! - [`lambda_control`]: the PI law estimating an equivalence factor from a state error;
//! - [`law`]: RT1's and RT2's co-state laws built on it;
//! - [`hamiltonian`]: the Hamiltonians' arithmetic and `λ ↔ s`;
//! - [`minimiser`]: exhaustive search over a grid of candidate controls (1-D or 2-D),
//!   golden-section refinement;
//! - [`table`]: linear interpolation on borrowed axes and values (every emsopt table's
//!   kernel).
//!
//! `emsopt-core` runs its RT1, RT2 and PMP through these modules: there is one
//! implementation. The plant model a step is evaluated with (maps, battery) is still the
//! caller's; its tables interpolate through [`table`].

#![no_std]
#![forbid(unsafe_code)]

pub mod hamiltonian;
pub mod lambda_control;
pub mod law;
pub mod minimiser;
pub mod table;
