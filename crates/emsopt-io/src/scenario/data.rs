//! Data a scenario names: [`DataRef`] (a bundled name or a path), the cycle and vehicle
//! readers behind `cycle.source` and `vehicle_file`.

use super::{lookup, merge_onto, VehicleSection};
use crate::bundled::{self};
use crate::csvio::CsvFile;
use crate::error::{Error, Result};
use crate::readers::{self};
use emsopt_core::cycle::Cycle;
use emsopt_core::vehicle::Vehicle;

use std::path::Path;

/// A reference to data in a scenario: a bundled item's name, or a file's path (relative to
/// the scenario file). A path ends in `.csv` or holds a `/` or `\\`; anything else is a
/// name. The one rule of `emsopt run`, `emsopt energy`, sweeps and the FMU.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DataRef<'a> {
    /// A bundled item (`emsopt list`).
    Bundled(&'a str),
    /// A file.
    File(&'a str),
}

impl<'a> DataRef<'a> {
    /// Whether `s` names a file (else a bundled item).
    pub fn is_file(s: &str) -> bool {
        matches!(DataRef::parse(s), DataRef::File(_))
    }

    /// What `s` refers to.
    pub fn parse(s: &'a str) -> Self {
        if s.ends_with(".csv") || s.ends_with(".vdri") || s.contains('/') || s.contains('\\') {
            DataRef::File(s)
        } else {
            DataRef::Bundled(s)
        }
    }
}

/// A drive cycle from `source` (a bundled name, or a CSV path relative to `base`) and its
/// provenance line; `field` names where `source` was given, for errors.
pub fn read_cycle(source: &str, base: &Path, field: &str) -> Result<(Cycle, String)> {
    read_cycle_with(
        source,
        base,
        field,
        emsopt_core::driver::DriverModel::default(),
    )
}

/// [`read_cycle`], a distance-based cycle driven by `driver`.
pub fn read_cycle_with(
    source: &str,
    base: &Path,
    field: &str,
    driver: emsopt_core::driver::DriverModel,
) -> Result<(Cycle, String)> {
    match DataRef::parse(source) {
        DataRef::File(f) => {
            let csv = CsvFile::read(&base.join(f))?;
            let name = Path::new(f)
                .file_stem()
                .map_or(f.to_string(), |s| s.to_string_lossy().into_owned());
            let unused = readers::cycle_unused_columns(&csv);
            let driven = if readers::is_distance_based(&csv) {
                format!(
                    "; a distance-based VECTO cycle driven into time by an ASSUMED driver accelerating at up to {} m/s² and braking at up to {} m/s² (cycle.driver_accel_mps2, driver_decel_mps2; no look-ahead coasting)",
                    driver.accel_mps2, driver.decel_mps2
                )
            } else {
                String::new()
            };
            Ok((
                readers::cycle_with(&csv, &name, driver)?,
                if unused.is_empty() {
                    format!("cycle: {f} (user file{}{driven})", csv.dialect_note())
                } else {
                    format!(
                        "cycle: {f} (user file{}{driven}; columns not used: {})",
                        csv.dialect_note(),
                        unused.join(", ")
                    )
                },
            ))
        }
        DataRef::Bundled(n) => {
            let b = lookup(bundled::CYCLES, n, field, "cycle", ".csv")?;
            let c = readers::cycle(
                &CsvFile::parse(&format!("bundled:{}", b.file), b.text)?,
                b.name,
            )?;
            Ok((
                c,
                format!("cycle: {} — public data, {}", b.name, b.provenance),
            ))
        }
    }
}

/// The formats a vehicle file is read in, by its extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum VehicleFormat {
    /// `.toml`: the keys of `[vehicle]`.
    Toml,
    /// `.yaml`, `.yml`: a FASTSim 3 vehicle.
    FastsimYaml,
}

impl VehicleFormat {
    fn of(path: &Path) -> Option<VehicleFormat> {
        if crate::fastsim::is_yaml(path) {
            return Some(VehicleFormat::FastsimYaml);
        }
        let ext = path.extension()?.to_str()?;
        ext.eq_ignore_ascii_case("toml")
            .then_some(VehicleFormat::Toml)
    }
}

/// A vehicle file, not yet validated, and a note when it is a peer's format: a TOML file
/// with the keys of `[vehicle]` (completed from the default vehicle as a scenario's
/// section is), or a FASTSim 3 vehicle YAML (`.yaml`, `.yml`: [`crate::fastsim`]). `action`
/// says what could not be read when it cannot (and names the option that gave it).
pub fn read_vehicle(path: &Path, action: &'static str) -> Result<(VehicleSection, Option<String>)> {
    let label = path.display().to_string();
    let format = VehicleFormat::of(path).ok_or_else(|| Error::Scenario {
        path: label.clone(),
        problem: format!(
            "a vehicle file is read by its extension: .toml (the keys of [vehicle]) or .yaml/.yml (a FASTSim 3 vehicle); '{}' is neither. Rename it, or convert it (a FASTSim 2 CSV or a JSON file is not read)",
            crate::bounded::clip(
                &path
                    .extension()
                    .map_or(String::new(), |e| format!(".{}", e.to_string_lossy()))
            )
        ),
    })?;
    let text = crate::bounded::read_text(path, &crate::bounded::SCENARIO, action)?;
    if format == VehicleFormat::FastsimYaml {
        let (v, note) = crate::fastsim::vehicle(&label, &text)?;
        return Ok((v, Some(note)));
    }
    let bad = |e: toml::de::Error| Error::Scenario {
        path: label.clone(),
        problem: crate::bounded::toml_problem(&text, &e),
    };
    let user: toml::Table = toml::from_str(&text).map_err(bad)?;
    vehicle_merged(&user).map(|v| (v, None)).map_err(|e| {
        // The direct parse's error names the line of an unknown key or a wrong type.
        match toml::from_str::<VehicleSection>(&text) {
            Err(direct) => bad(direct),
            Ok(_) => bad(e),
        }
    })
}

/// The keys of `[vehicle]` in `user` completed from the default vehicle, with
/// [`ALTERNATIVE_KEYS`]' rule (coast-down coefficients replace the body's figures).
pub(super) fn vehicle_merged(
    user: &toml::Table,
) -> std::result::Result<VehicleSection, toml::de::Error> {
    let mut base = toml::Table::try_from(VehicleSection::default())
        .map_err(|e| <toml::de::Error as serde::de::Error>::custom(e.to_string()))?;
    merge_onto(&mut base, user, "vehicle");
    toml::Value::Table(base).try_into()
}

/// A vehicle file (`emsopt energy --vehicle`), read and checked; errors name the file.
/// With the note of [`read_vehicle`] for a peer's format.
pub fn read_vehicle_file(path: &Path) -> Result<(Vehicle, Option<String>)> {
    let (v, note) = read_vehicle(path, "cannot read the vehicle file (--vehicle)")?;
    let v = v
        .vehicle()
        .map_err(Error::model(path.display().to_string()))?;
    Ok((v, note))
}

/// A vehicle from the keys of `[vehicle]` (the ADVISOR small car's values where a key is
/// left out, coast-down coefficients replacing the body's figures), checked; `label`
/// names it in errors.
pub fn vehicle_from_table(label: &str, t: toml::Table) -> Result<Vehicle> {
    let v = vehicle_merged(&t).map_err(|e: toml::de::Error| Error::Scenario {
        path: label.to_string(),
        problem: crate::bounded::clip_message(&e.to_string()),
    })?;
    v.vehicle().map_err(Error::model(label))
}
