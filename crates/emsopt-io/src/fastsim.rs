//! FASTSim 3 vehicle files (YAML, as `Vehicle.to_yaml()` writes them and as FASTSim's
//! resources hold them): the chassis and the mass become an emsopt [`Vehicle`]; what
//! emsopt does not use (the powertrain, the auxiliary load, the run state) is named in a
//! note, never dropped in silence.
//!
//! | FASTSim 3 | emsopt |
//! |---|---|
//! | `mass_kilograms` (else `chassis.mass_kilograms`) | `mass_kg` |
//! | `chassis.drag_coef` | `drag_coefficient` |
//! | `chassis.frontal_area_square_meters` | `frontal_area_m2` |
//! | `chassis.wheel_rr_coef` | `rolling_resistance` |
//! | `chassis.wheel_radius_meters` | `wheel_radius_m` |
//! | `chassis.wheel_inertia_kilogram_square_meters` × `chassis.num_wheels` | `rotating_inertia_kgm2` |
//!
//! Air density and gravity keep emsopt's 1.2 kg/m³ and 9.81 m/s², FASTSim 3's own values
//! for a run at its default conditions.

use crate::{Error, Result};
use emsopt_core::vehicle::Vehicle;
use yaml_rust2::{Yaml, YamlLoader};

/// The chassis keys emsopt reads.
const CHASSIS_USED: [&str; 6] = [
    "drag_coef",
    "frontal_area_square_meters",
    "wheel_rr_coef",
    "wheel_radius_meters",
    "wheel_inertia_kilogram_square_meters",
    "num_wheels",
];

/// The top-level keys that hold a run's state, not the vehicle's description.
const RUN_STATE: [&str; 3] = ["state", "history", "save_interval"];

/// Whether `path` names a YAML file (by its extension).
pub fn is_yaml(path: &std::path::Path) -> bool {
    matches!(
        path.extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref(),
        Some("yaml" | "yml")
    )
}

/// A FASTSim 3 vehicle read from `text` (`path` names it in errors), and the note naming
/// what was read and what emsopt does not use.
pub fn vehicle(path: &str, text: &str) -> Result<(Vehicle, String)> {
    let bad = |problem: String| Error::Scenario {
        path: path.to_string(),
        problem,
    };
    let docs = YamlLoader::load_from_str(text).map_err(|e| {
        bad(format!(
            "line {}: not YAML: {}",
            e.marker().line(),
            e.info()
        ))
    })?;
    let root = match docs.as_slice() {
        [one @ Yaml::Hash(_)] => one,
        _ => {
            return Err(bad(
                "not a FASTSim 3 vehicle: expected one YAML document, a mapping with `chassis` and `mass_kilograms` (as FASTSim's `Vehicle.to_yaml()` writes it)".into(),
            ))
        }
    };
    let chassis = &root["chassis"];
    if !matches!(chassis, Yaml::Hash(_)) {
        return Err(bad(
            "no `chassis` mapping: emsopt reads a FASTSim 3 vehicle's chassis (drag_coef, frontal_area_square_meters, wheel_rr_coef, wheel_radius_meters, …); FASTSim 2 vehicle files are not read".into(),
        ));
    }
    let number = |node: &Yaml, key: &str| -> Result<f64> {
        let v = match node {
            Yaml::Real(_) => node.as_f64(),
            Yaml::Integer(i) => Some(*i as f64),
            _ => None,
        };
        v.filter(|v| v.is_finite()).ok_or_else(|| {
            bad(format!(
                "`{key}` is {}: a finite number is needed",
                describe(node)
            ))
        })
    };
    let field = |key: &str| number(&chassis[key], &format!("chassis.{key}"));
    let mass = match (&root["mass_kilograms"], &chassis["mass_kilograms"]) {
        (top, _) if !top.is_null() && !top.is_badvalue() => number(top, "mass_kilograms")?,
        (_, c) if !c.is_null() && !c.is_badvalue() => number(c, "chassis.mass_kilograms")?,
        _ => {
            return Err(bad(
                "`mass_kilograms` is null: FASTSim derives it from its components' masses, which emsopt does not model; set `mass_kilograms` (kg) at the top level, e.g. from FASTSim's `veh.mass_kilograms` after `SimDrive.init()`".into(),
            ))
        }
    };
    let v = Vehicle {
        mass_kg: mass,
        drag_coefficient: Some(field("drag_coef")?),
        frontal_area_m2: Some(field("frontal_area_square_meters")?),
        rolling_resistance: Some(field("wheel_rr_coef")?),
        f0_n: None,
        f1_n_per_kmh: None,
        f2_n_per_kmh2: None,
        wheel_radius_m: field("wheel_radius_meters")?,
        rotating_inertia_kgm2: field("wheel_inertia_kilogram_square_meters")?
            * field("num_wheels")?,
        ..Vehicle::default()
    };
    v.validate().map_err(Error::model(path))?;
    let keys = |node: &Yaml| -> Vec<String> {
        node.as_hash()
            .map(|h| {
                h.keys()
                    .filter_map(|k| k.as_str().map(String::from))
                    .collect()
            })
            .unwrap_or_default()
    };
    let unused_top: Vec<String> = keys(root)
        .into_iter()
        .filter(|k| {
            !["name", "chassis", "mass_kilograms"].contains(&k.as_str())
                && !RUN_STATE.contains(&k.as_str())
        })
        .collect();
    let unused_chassis: Vec<String> = keys(chassis)
        .into_iter()
        .filter(|k| !CHASSIS_USED.contains(&k.as_str()) && k != "mass_kilograms")
        .map(|k| format!("chassis.{k}"))
        .collect();
    let name = root["name"].as_str().unwrap_or("unnamed");
    let note = format!(
        "vehicle: FASTSim 3 vehicle '{name}' from {path}: mass, drag, frontal area, rolling resistance, wheel radius and wheel inertia read; not used by emsopt (its engine, gearbox, alternator and loads come from the scenario): {}; air density 1.2 kg/m³ and g = 9.81 m/s² (emsopt's and FASTSim's defaults)",
        unused_top
            .iter()
            .chain(&unused_chassis)
            .map(String::as_str)
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok((v, note))
}

fn describe(node: &Yaml) -> String {
    match node {
        Yaml::BadValue => "missing".into(),
        Yaml::Null => "null".into(),
        Yaml::String(s) => format!("the text '{s}'"),
        Yaml::Real(r) => format!("'{r}'"),
        Yaml::Boolean(b) => format!("{b}"),
        Yaml::Array(_) => "a list".into(),
        Yaml::Hash(_) => "a mapping".into(),
        _ => "not a number".into(),
    }
}
