//! One module per command; [`load`], the scenario a command names, is theirs to share.

pub(crate) mod energy;
pub(crate) mod fmu;
pub(crate) mod list;
pub(crate) mod manpage;
pub(crate) mod plot;
pub(crate) mod run;
pub(crate) mod sweep;

use anyhow::Result;
use emsopt_io::scenario::Scenario;
use std::path::{Path, PathBuf};

pub(crate) fn load(path: Option<&Path>) -> Result<(Scenario, String, PathBuf)> {
    match path {
        Some(p) => {
            let s = Scenario::read(p)?;
            let base = p.parent().map(Path::to_path_buf).unwrap_or_default();
            Ok((s, p.display().to_string(), base))
        }
        None => Ok((
            Scenario::default(),
            "bundled default scenario".into(),
            PathBuf::from("."),
        )),
    }
}
