//! A sweep's points from its file: the full factorial of `[axes]`, an explicit `points` list,
//! or `points_csv`, checked unique.

use super::{bad, value_text, Point, MAX_POINTS};
use crate::error::{Error, Result};
use crate::scenario::Scenario;
use emsopt_core::strategy::Strategy;
use std::path::Path;

pub(super) fn factorial(label: &str, axes: &toml::Table) -> Result<(Vec<String>, Vec<Point>)> {
    if axes.is_empty() {
        return Err(bad(label, "axes = {} names no key: nothing to sweep. Add e.g. [axes] \"battery.capacity_ah\" = [40, 70, 100]".into()));
    }
    let mut names = Vec::new();
    let mut values = Vec::new();
    for (k, v) in axes {
        let list = match v {
            toml::Value::Array(a) if !a.is_empty() => a.clone(),
            _ => {
                return Err(bad(
                    label,
                    format!(
                    "axes.\"{k}\" = {}: expected a non-empty list of values, e.g. [40, 70, 100]",
                    crate::bounded::clip(&v.to_string())
                ),
                ))
            }
        };
        let mut seen = std::collections::HashSet::with_capacity(list.len());
        for a in &list {
            if !seen.insert(value_text(a)) {
                return Err(bad(
                    label,
                    format!(
                        "axes.\"{k}\" lists {} twice: each value once, or points would repeat",
                        crate::bounded::clip(&a.to_string())
                    ),
                ));
            }
        }
        names.push(k.clone());
        values.push(list);
    }
    let total = values
        .iter()
        .try_fold(1usize, |n, v| n.checked_mul(v.len()))
        .filter(|&n| n <= MAX_POINTS)
        .ok_or_else(|| {
            bad(
                label,
                format!("more than {MAX_POINTS} points: split the sweep"),
            )
        })?;
    let mut points = Vec::with_capacity(total);
    for index in 0..total {
        // The last axis varies fastest.
        let mut rest = index;
        let mut params = vec![(String::new(), toml::Value::Boolean(false)); names.len()];
        for a in (0..names.len()).rev() {
            let n = values[a].len();
            params[a] = (names[a].clone(), values[a][rest % n].clone());
            rest /= n;
        }
        points.push(point(index, params));
    }
    Ok((names, points))
}

pub(super) fn listed(label: &str, list: &[toml::Table]) -> Result<(Vec<String>, Vec<Point>)> {
    if list.is_empty() {
        return Err(bad(label, "points = []: list at least one point".into()));
    }
    let mut names: Vec<String> = Vec::new();
    for t in list {
        for k in t.keys() {
            if !names.contains(k) {
                names.push(k.clone());
            }
        }
    }
    if list.len() > MAX_POINTS {
        return Err(bad(
            label,
            format!("more than {MAX_POINTS} points: split the sweep"),
        ));
    }
    let points: Vec<Point> = list
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let params = names
                .iter()
                .filter_map(|n| t.get(n).map(|v| (n.clone(), v.clone())))
                .collect();
            point(i, params)
        })
        .collect();
    unique(label, &points)?;
    Ok((names, points))
}

/// An explicit list of points from a CSV file (`points_csv`): the header names the keys
/// (dotted scenario keys, each once), each row is a point; a cell is an integer, a float or
/// `true`/`false` when it reads as one (`40` an integer, `40.0` a float, as TOML writes
/// them), else text; an empty cell leaves that key at the base's value for the point. The
/// file is read as text and streamed row by row into the points, so a design of 100 000
/// points is held once, as points (a TOML `points` list of that size is held three times
/// over by the TOML parser first).
pub(super) fn points_from_csv(path: &Path) -> Result<(Vec<String>, Vec<Point>)> {
    let shown = path.display().to_string();
    let text =
        crate::bounded::read_text(path, &crate::bounded::POINTS, "cannot read the points file")?;
    let at = |line: u64, problem: String| Error::Csv {
        path: shown.clone(),
        line,
        problem,
    };
    let mut r = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let names: Vec<String> = r
        .headers()
        .map_err(|e| at(1, format!("cannot read the header: {e}")))?
        .iter()
        .map(str::to_string)
        .collect();
    if names.is_empty() || names.iter().any(String::is_empty) {
        return Err(at(1, format!("the header {names:?} names an empty key: give one dotted scenario key per column, e.g. battery.capacity_ah,loads.aux.power_w")));
    }
    for (i, n) in names.iter().enumerate() {
        if names[..i].contains(n) {
            return Err(at(1, format!("the header names {n} twice: each key once")));
        }
    }
    let mut points = Vec::new();
    let mut record = csv::StringRecord::new();
    loop {
        let line = r.position().line();
        match r.read_record(&mut record) {
            Ok(false) => break,
            Ok(true) => {}
            Err(e) => return Err(at(line, format!("{e}: one cell per key of the header"))),
        }
        if points.len() == MAX_POINTS {
            return Err(at(
                line,
                format!("more than {MAX_POINTS} points: split the sweep"),
            ));
        }
        let params: Vec<(String, toml::Value)> = names
            .iter()
            .zip(record.iter())
            .filter(|(_, cell)| !cell.is_empty())
            .map(|(k, cell)| (k.clone(), cell_value(cell)))
            .collect();
        if params.is_empty() {
            return Err(at(
                line,
                "every cell is empty: a point sets at least one key (or delete the line)".into(),
            ));
        }
        points.push(point(points.len(), params));
    }
    if points.is_empty() {
        return Err(at(
            1,
            "no points: one row per point below the header".into(),
        ));
    }
    unique(&shown, &points)?;
    Ok((names, points))
}

/// A CSV cell as the TOML value it reads as: integer, float, boolean, else text.
pub(super) fn cell_value(cell: &str) -> toml::Value {
    if let Ok(i) = cell.parse::<i64>() {
        return toml::Value::Integer(i);
    }
    match cell {
        "true" => return toml::Value::Boolean(true),
        "false" => return toml::Value::Boolean(false),
        _ => {}
    }
    let numeric = cell
        .bytes()
        .all(|b| b.is_ascii_digit() || matches!(b, b'.' | b'e' | b'E' | b'+' | b'-'));
    match cell.parse::<f64>() {
        Ok(x) if numeric && x.is_finite() => toml::Value::Float(x),
        _ => toml::Value::String(cell.to_string()),
    }
}

/// The base scenario of a sweep as a table: `strategies` in place of its own, its vehicle
/// file's values as its `[vehicle]` (a sweep writes no provenance, so a peer's file's note,
/// what it does not use, is shown by `emsopt run`, not here).
pub(super) fn prepare(
    label: &str,
    scenario: &mut Scenario,
    base_dir: &Path,
    strategies: Option<&[Strategy]>,
) -> Result<toml::Table> {
    if let Some(st) = strategies {
        if st.is_empty() {
            return Err(bad(
                label,
                "strategies = []: name at least one strategy, e.g. [\"BL1\", \"OPTI1\", \"RT1\"]"
                    .into(),
            ));
        }
        scenario.strategies.run = st.to_vec();
    }
    scenario.resolve_vehicle(base_dir)?;
    toml::Table::try_from(&*scenario)
        .map_err(|e| bad(label, format!("cannot represent the base scenario: {e}")))
}

/// Refuses two points with the same key, by hashing (linear in the points).
pub(super) fn unique(label: &str, points: &[Point]) -> Result<()> {
    let mut first: std::collections::HashMap<&str, usize> =
        std::collections::HashMap::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        if let Some(j) = first.insert(p.key.as_str(), i) {
            return Err(bad(
                label,
                format!(
                    "points {j} and {i} are the same ({}): list each point once",
                    crate::bounded::clip(&p.key)
                ),
            ));
        }
    }
    Ok(())
}

pub(super) fn point(index: usize, params: Vec<(String, toml::Value)>) -> Point {
    let key = params
        .iter()
        .map(|(k, v)| format!("{k}={}", value_text(v)))
        .collect::<Vec<_>>()
        .join(";");
    Point { index, key, params }
}
