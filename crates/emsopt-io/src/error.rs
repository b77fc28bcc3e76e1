//! The one error type of `emsopt-io`: every variant names the file, and where it
//! applies the line, the field and the value, and says how to fix it. The underlying
//! error is part of the message (not a `source()`), so a chain printer shows it once.

use thiserror::Error;

/// Errors while reading inputs or writing outputs.
#[derive(Debug, Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{path}: {action}: {cause}")]
    Io {
        path: String,
        action: &'static str,
        cause: std::io::Error,
    },

    /// A CSV file is malformed.
    #[error("{path}:{line}: {problem}")]
    Csv {
        path: String,
        line: u64,
        problem: String,
    },

    /// A scenario file is malformed (TOML syntax, unknown key, wrong type).
    #[error("{path}: {problem}")]
    Scenario { path: String, problem: String },

    /// A bundled item does not exist.
    #[error("{field}: no bundled {kind} named '{name}'; bundled ones are: {known}. To use your own, give a path ending in {ext}")]
    UnknownBundled {
        field: String,
        kind: &'static str,
        name: String,
        known: String,
        ext: &'static str,
    },

    /// The caller stopped the work (`Progress::cancelled`).
    #[error("cancelled by the caller")]
    Cancelled,

    /// The model rejected what the file described.
    #[error("{context}: {cause}")]
    Model {
        context: String,
        cause: emsopt_core::Error,
    },
}

/// Result with the io error.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// A model error's parameter put under `section` of the scenario
    /// ([`emsopt_core::Error::in_section`]); other errors unchanged.
    pub fn in_section(self, section: &str) -> Error {
        match self {
            Error::Model { context, cause } => Error::Model {
                context,
                cause: cause.in_section(section),
            },
            e => e,
        }
    }

    /// [`Error::model`] with the parameter put under `section`.
    pub fn model_in(
        context: impl Into<String>,
        section: &'static str,
    ) -> impl FnOnce(emsopt_core::Error) -> Error {
        let context = context.into();
        move |cause| Error::Model {
            context,
            cause: cause.in_section(section),
        }
    }

    /// Wraps a core error with the file or field it came from.
    pub fn model(context: impl Into<String>) -> impl FnOnce(emsopt_core::Error) -> Error {
        let context = context.into();
        move |cause| Error::Model { context, cause }
    }
}
