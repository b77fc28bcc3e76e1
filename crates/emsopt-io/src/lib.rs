//! emsopt-io: everything that touches files, and the runs a scenario asks for.
//!
//! - [`bundled`]: the public data compiled into the program, with provenance;
//! - [`csvio`], [`readers`]: CSV files to model objects, errors naming file and line;
//! - [`fastsim`]: FASTSim 3 vehicle files (YAML) read as a [`emsopt_core::vehicle::Vehicle`];
//! - [`scenario`]: the scenario TOML and its resolution into a model ([`scenario::Setup`]);
//! - [`study`]: runs the strategies a scenario names;
//! - [`runner`]: the whole of `emsopt run` from scenario to summary, for every front end;
//! - [`output`]: summary JSON, time-series CSV, written atomically;
//! - [`columns`]: the time series' columns, one table of name, unit and value;
//! - [`sweep`]: design sweeps over scenario keys, resumable and shardable.

pub mod bundled;
pub mod columns;
pub mod csvio;
pub mod error;
pub mod fastsim;
pub mod output;
pub mod readers;
pub mod runner;
pub mod scenario;
pub mod study;
pub mod sweep;

pub use error::{Error, Result};
