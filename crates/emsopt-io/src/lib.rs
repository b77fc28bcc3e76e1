//! emsopt-io: everything that touches files, and the runs a scenario asks for.
//!
//! - [`bounded`]: every user file read within its kind's byte and line bounds, echoes clipped;
//! - [`bundled`]: the public data compiled into the program, with provenance;
//! - [`csvio`], [`readers`]: CSV files to model objects, errors naming file and line;
//! - [`fastsim`]: FASTSim 3 vehicle files (YAML) read as a [`scenario::VehicleSection`];
//! - [`scenario`]: the scenario TOML and its resolution into a model ([`scenario::Setup`]);
//! - [`study`]: runs the strategies a scenario names;
//! - [`runner`]: the whole of `emsopt run` from scenario to summary, for every front end;
//! - [`output`]: summary JSON, time-series CSV, written atomically;
//! - [`columns`]: the time series' columns, one table of name, unit and value;
//! - `sweep`: design sweeps over scenario keys, resumable and shardable;
//! - `design`: sampled sweep designs (Latin hypercube, Sobol), reproducible from a seed.
//!
//! The last two are the `sweep` feature (on by default; the FMU and the C ABI build without it).

pub mod bounded;
pub mod bundled;
pub mod columns;
pub mod csvio;
#[cfg(feature = "sweep")]
pub mod design;
pub mod error;
pub mod fastsim;
pub mod output;
pub mod readers;
pub mod runner;
pub mod scenario;
pub mod study;
#[cfg(feature = "sweep")]
pub mod sweep;

pub use error::{Error, Result};

/// The commit emsopt was built from (by `build.rs`, when built inside its git repository).
pub const COMMIT: Option<&str> = option_env!("EMSOPT_GIT_COMMIT");

/// The version with the commit it was built from, as `--version` prints it:
/// `0.1.0 (commit 9a150f3…)`, or `(commit unknown: …)` for a build outside the repository.
pub fn version() -> &'static str {
    static V: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    V.get_or_init(|| {
        let v = env!("CARGO_PKG_VERSION");
        match COMMIT {
            Some(c) => format!("{v} (commit {c})"),
            None => format!(
                "{v} (commit unknown: built outside its git repository, e.g. from a package)"
            ),
        }
    })
}
