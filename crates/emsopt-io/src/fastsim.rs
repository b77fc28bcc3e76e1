//! FASTSim 3 vehicle files (YAML, as `Vehicle.to_yaml()` writes them and as FASTSim's
//! resources hold them): the chassis and the mass become an emsopt `[vehicle]` ([`VehicleSection`]); what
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

use crate::scenario::VehicleSection;
use crate::{Error, Result};
use yaml_rust2::parser::{Event, MarkedEventReceiver, Parser};
use yaml_rust2::scanner::Marker;
use yaml_rust2::{Yaml, YamlLoader};

/// Most nodes a vehicle file may expand to, aliases expanded (FASTSim's own vehicles have a
/// few hundred): a file of nested aliases ("billion laughs") is refused before it is built.
pub const MAX_NODES: u64 = 100_000;

/// Most nesting levels of mappings and sequences (FASTSim's vehicles have about six).
pub const MAX_DEPTH: usize = 64;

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
pub fn vehicle(path: &str, text: &str) -> Result<(VehicleSection, String)> {
    let bad = |problem: String| Error::Scenario {
        path: path.to_string(),
        problem,
    };
    check_expansion(text).map_err(bad)?;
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
    let v = VehicleSection {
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
        ..VehicleSection::default()
    };
    v.vehicle().map_err(Error::model(path))?;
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

/// Counts the nodes `text` expands to and its nesting depth from the parser's events, with
/// no tree built: an alias counts as the size of the node it names. An error names the line
/// where a bound was passed.
fn check_expansion(text: &str) -> std::result::Result<(), String> {
    let mut budget = Budget::default();
    let mut parser = Parser::new_from_str(text);
    parser
        .load(&mut budget, true)
        .map_err(|e| format!("line {}: not YAML: {}", e.marker().line(), e.info()))?;
    match budget.exceeded {
        None => Ok(()),
        Some((line, Bound::Nodes)) => Err(format!(
            "line {line}: the file expands to more than {MAX_NODES} nodes through its aliases (*name repeating an &name anchor); a FASTSim 3 vehicle has a few hundred. Not read"
        )),
        Some((line, Bound::Depth)) => Err(format!(
            "line {line}: mappings and lists nested more than {MAX_DEPTH} deep; a FASTSim 3 vehicle nests about six. Not read"
        )),
    }
}

#[derive(Clone, Copy, Debug)]
enum Bound {
    Nodes,
    Depth,
}

/// The event counter of [`check_expansion`].
#[derive(Default)]
struct Budget {
    /// Nodes so far, aliases expanded (saturating).
    nodes: u64,
    /// The open mappings and sequences: their anchor and the node count at their start.
    open: Vec<(usize, u64)>,
    /// Each anchor's expanded size, by anchor id.
    sizes: std::collections::HashMap<usize, u64>,
    /// The first bound passed, and its line.
    exceeded: Option<(usize, Bound)>,
}

impl Budget {
    fn add(&mut self, n: u64, mark: Marker) {
        self.nodes = self.nodes.saturating_add(n);
        if self.nodes > MAX_NODES && self.exceeded.is_none() {
            self.exceeded = Some((mark.line(), Bound::Nodes));
        }
    }
}

impl MarkedEventReceiver for Budget {
    fn on_event(&mut self, ev: Event, mark: Marker) {
        if self.exceeded.is_some() {
            return;
        }
        match ev {
            Event::Scalar(_, _, anchor, _) => {
                self.add(1, mark);
                if anchor > 0 {
                    self.sizes.insert(anchor, 1);
                }
            }
            Event::Alias(id) => {
                let n = self.sizes.get(&id).copied().unwrap_or(1);
                self.add(n, mark);
            }
            Event::SequenceStart(anchor, _) | Event::MappingStart(anchor, _) => {
                self.add(1, mark);
                self.open.push((anchor, self.nodes));
                if self.open.len() > MAX_DEPTH {
                    self.exceeded = Some((mark.line(), Bound::Depth));
                }
            }
            Event::SequenceEnd | Event::MappingEnd => {
                if let Some((anchor, start)) = self.open.pop() {
                    if anchor > 0 {
                        self.sizes.insert(anchor, self.nodes - start + 1);
                    }
                }
            }
            _ => {}
        }
    }
}

fn describe(node: &Yaml) -> String {
    match node {
        Yaml::BadValue => "missing".into(),
        Yaml::Null => "null".into(),
        Yaml::String(s) => format!("the text '{}'", crate::bounded::clip(s)),
        Yaml::Real(r) => format!("'{r}'"),
        Yaml::Boolean(b) => format!("{b}"),
        Yaml::Array(_) => "a list".into(),
        Yaml::Hash(_) => "a mapping".into(),
        _ => "not a number".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `levels` levels of nine aliases of the level below: 9^levels nodes.
    fn laughs(levels: usize) -> String {
        let mut t = String::from("a0: &a0 [\"lol\"]\n");
        for i in 1..=levels {
            let refs = vec![format!("*a{}", i - 1); 9].join(", ");
            t.push_str(&format!("a{i}: &a{i} [{refs}]\n"));
        }
        t
    }

    #[test]
    fn nested_aliases_are_counted_expanded_and_refused() {
        // 9^5 = 59 049 expanded nodes at the last level, with the levels below: under the bound.
        assert!(check_expansion(&laughs(4)).is_ok());
        let e = check_expansion(&laughs(9)).unwrap_err();
        assert!(e.contains("more than 100000 nodes"), "{e}");
        let e = vehicle("bomb.yaml", &laughs(9)).unwrap_err().to_string();
        assert!(e.starts_with("bomb.yaml: line "), "{e}");
    }

    #[test]
    fn deep_nesting_is_refused() {
        let deep = format!("{}{}", "[".repeat(MAX_DEPTH + 1), "]".repeat(MAX_DEPTH + 1));
        let e = check_expansion(&deep).unwrap_err();
        assert!(e.contains("nested more than 64 deep"), "{e}");
        let ok = format!("{}{}", "[".repeat(MAX_DEPTH), "]".repeat(MAX_DEPTH));
        assert!(check_expansion(&ok).is_ok());
    }

    #[test]
    fn an_alias_counts_what_it_names() {
        let mut b = Budget::default();
        let mut p = Parser::new_from_str("x: &x {a: 1, b: [2, 3]}\ny: *x\nz: *x\n");
        p.load(&mut b, true).unwrap();
        // The root mapping, the keys x, y, z, and three copies of the seven nodes of x's
        // mapping (itself, a, 1, b, the list, 2, 3).
        assert_eq!(b.nodes, 1 + 3 + 3 * 7);
        assert!(b.exceeded.is_none());
    }
}
