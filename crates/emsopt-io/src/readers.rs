//! From CSV files to model objects: cycles, engine maps, batteries, alternator maps,
//! load series. Units are converted here, at the edge.

use crate::csvio::CsvFile;
use crate::error::{Error, Result};
use emsopt_core::alternator::{Alternator, AlternatorSource, RPM};
use emsopt_core::battery::Battery;
use emsopt_core::cycle::{Cycle, MAX_GEAR};
use emsopt_core::driver::{drive_distance_cycle, DistanceRow, DriverModel};
use emsopt_core::engine::{Engine, EngineMap, EngineSpec};
use emsopt_core::loads::Drawn;
use emsopt_core::table::{OutOfRange, Table1, Table2};

/// Checks that column `c` (already read as `v`) strictly increases, naming the line.
fn increasing(csv: &CsvFile, c: usize, v: &[f64]) -> Result<()> {
    for r in 1..v.len() {
        if v[r] <= v[r - 1] {
            return Err(csv.error_at(
                r,
                format!(
                    "column '{}': {} does not increase (previous row {}); sort the rows and remove duplicates",
                    csv.header(c),
                    v[r],
                    v[r - 1]
                ),
            ));
        }
    }
    Ok(())
}

/// Time columns a cycle may give, each in seconds (VECTO's time-based cycles: `<t>`).
const TIME_COLUMNS: [&str; 3] = ["time_s", "time_seconds", "<t>"];

/// Speed columns a cycle may give, with the factor to m/s: the unit is in the name
/// (FASTSim 3 writes `speed_meters_per_second`; VECTO's `<v>` is in km/h).
const SPEED_COLUMNS: [(&str, f64); 5] = [
    ("speed_kmh", 1.0 / 3.6),
    ("speed_mps", 1.0),
    ("speed_meters_per_second", 1.0),
    ("speed_mph", 0.44704),
    ("<v>", 1.0 / 3.6),
];

/// Grade columns, with the factor to a fraction (FASTSim's `grade` is a fraction, VECTO's
/// `<grad>` a percentage).
const GRADE_COLUMNS: [(&str, f64); 3] = [("grade_pct", 0.01), ("grade", 1.0), ("<grad>", 0.01)];

/// The one column of `names` the file has: none, or an error when it has several.
fn one_of(csv: &CsvFile, what: &str, names: &[&str]) -> Result<Option<usize>> {
    let found: Vec<&str> = names
        .iter()
        .copied()
        .filter(|n| csv.column(&[n]).is_some())
        .collect();
    match found.as_slice() {
        [] => Ok(None),
        [one] => Ok(csv.column(&[one])),
        many => Err(Error::Csv {
            path: csv.label.clone(),
            line: 1,
            problem: format!(
                "{} {what} columns ({}): give one, the unit in its name",
                many.len(),
                many.join(", ")
            ),
        }),
    }
}

/// The columns of a cycle file that [`cycle`] does not read (FASTSim's `dist_meters`,
/// `temp_amb_air_kelvin`, …), for the provenance: read or said, never dropped silently.
pub fn cycle_unused_columns(csv: &CsvFile) -> Vec<String> {
    let distance_based = is_distance_based(csv);
    let used = |h: &str| {
        TIME_COLUMNS.iter().any(|n| h.eq_ignore_ascii_case(n))
            || SPEED_COLUMNS.iter().any(|(n, _)| h.eq_ignore_ascii_case(n))
            || GRADE_COLUMNS.iter().any(|(n, _)| h.eq_ignore_ascii_case(n))
            || h.eq_ignore_ascii_case("gear")
            || (distance_based && ["<s>", "<stop>"].contains(&h))
    };
    csv.headers().iter().filter(|h| !used(h)).cloned().collect()
}

/// A cycle from a time column (`time_s`, FASTSim's `time_seconds` or VECTO's `<t>`), one
/// speed column named with its unit (`speed_kmh`, `speed_mps`, `speed_meters_per_second`,
/// `speed_mph`, VECTO's `<v>` in km/h), optional `gear` (0..5) and an optional grade
/// (`grade_pct` or VECTO's `<grad>` in %, or FASTSim's `grade` as a fraction).
pub fn cycle(csv: &CsvFile, name: &str) -> Result<Cycle> {
    cycle_with(csv, name, DriverModel::default())
}

/// Whether `csv` is a distance-based VECTO cycle (`<s>` without `<t>`).
pub fn is_distance_based(csv: &CsvFile) -> bool {
    csv.column(&["<s>"]).is_some() && csv.column(&["<t>"]).is_none()
}

/// [`cycle`], a distance-based VECTO cycle (`<s>` in m, `<v>` in km/h, `<stop>` in s,
/// optional `<grad>` in %) driven into a time-based one by `driver`
/// ([`emsopt_core::driver`]).
pub fn cycle_with(csv: &CsvFile, name: &str, driver: DriverModel) -> Result<Cycle> {
    if is_distance_based(csv) {
        let s = csv.numbers(csv.require(&["<s>"])?)?;
        let v = csv.numbers(csv.require(&["<v>"])?)?;
        let stop = csv.numbers(csv.require(&["<stop>"])?)?;
        let grad = match csv.column(&["<grad>"]) {
            Some(c) => csv.numbers(c)?,
            None => vec![0.0; s.len()],
        };
        let rows: Vec<DistanceRow> = (0..s.len())
            .map(|i| DistanceRow {
                s_m: s[i],
                v_mps: v[i] / 3.6,
                stop_s: stop[i],
                grade: grad[i] / 100.0,
            })
            .collect();
        return drive_distance_cycle(name, &rows, driver).map_err(Error::model(format!(
            "{} (a distance-based VECTO cycle; its rows counted from 0 below the header)",
            csv.label
        )));
    }
    let tc = match one_of(csv, "time", &TIME_COLUMNS)? {
        Some(c) => c,
        None => csv.require(&TIME_COLUMNS)?,
    };
    let t = csv.numbers(tc)?;
    let speed_names: Vec<&str> = SPEED_COLUMNS.iter().map(|(n, _)| *n).collect();
    let sc = match one_of(csv, "speed", &speed_names)? {
        Some(c) => c,
        None => csv.require(&speed_names)?,
    };
    let to_mps = SPEED_COLUMNS
        .iter()
        .find(|(n, _)| csv.headers()[sc].eq_ignore_ascii_case(n))
        .map_or(1.0, |(_, f)| *f);
    let speed: Vec<f64> = if to_mps == 1.0 {
        csv.numbers(sc)?
    } else if to_mps == 1.0 / 3.6 {
        // Divided, as before, rather than multiplied by a rounded 1/3.6.
        csv.numbers(sc)?.into_iter().map(|v| v / 3.6).collect()
    } else {
        csv.numbers(sc)?.into_iter().map(|v| v * to_mps).collect()
    };
    for (r, (&ti, &v)) in t.iter().zip(&speed).enumerate() {
        if r > 0 && ti <= t[r - 1] {
            return Err(csv.error_at(
                r,
                format!("time_s {ti} does not increase (previous row {}); times must be strictly increasing", t[r - 1]),
            ));
        }
        if v < 0.0 {
            return Err(csv.error_at(
                r,
                format!("negative speed {:.3} km/h; speeds must be ≥ 0", v * 3.6),
            ));
        }
    }
    let gear = match csv.column(&["gear"]) {
        Some(c) => {
            let raw = csv.numbers(c)?;
            let mut g = Vec::with_capacity(raw.len());
            for (r, v) in raw.into_iter().enumerate() {
                if v.fract() != 0.0 || !(0.0..=MAX_GEAR as f64).contains(&v) {
                    return Err(csv.error_at(
                        r,
                        format!("gear {v} is out of range; use 0 (neutral) to {MAX_GEAR}"),
                    ));
                }
                g.push(v as u8);
            }
            Some(g)
        }
        None => None,
    };
    let grade_names: Vec<&str> = GRADE_COLUMNS.iter().map(|(n, _)| *n).collect();
    let grade = match one_of(csv, "grade", &grade_names)? {
        Some(c)
            if csv.headers()[c].eq_ignore_ascii_case("grade_pct")
                || csv.headers()[c] == "<grad>" =>
        {
            Some(csv.numbers(c)?.into_iter().map(|p| p / 100.0).collect())
        }
        Some(c) => Some(csv.numbers(c)?),
        None => None,
    };
    Cycle::new(name, t, speed, gear, grade, MAX_GEAR).map_err(Error::model(csv.label.clone()))
}

/// Reads an engine map in long format: one row per (speed, torque) node with columns
/// `speed_rad_s` (or `speed_rpm`), `torque_nm`, `fuel_g_per_s`, and optionally
/// `hc_g_per_s`, `co_g_per_s`, `nox_g_per_s`; the nodes must form a full grid.
pub fn engine_map(csv: &CsvFile) -> Result<EngineMap> {
    let speed = match csv.column(&["speed_rad_s"]) {
        Some(c) => csv.numbers(c)?,
        None => csv
            .numbers(csv.require(&["speed_rad_s", "speed_rpm"])?)?
            .into_iter()
            .map(|n| n * RPM)
            .collect(),
    };
    let torque = csv.numbers(csv.require(&["torque_nm"])?)?;
    let fuel: Vec<f64> = csv
        .numbers(csv.require(&["fuel_g_per_s"])?)?
        .into_iter()
        .map(|g| g / 1000.0)
        .collect();
    let mut speeds: Vec<f64> = Vec::new();
    let mut torques: Vec<f64> = Vec::new();
    for (&w, &t) in speed.iter().zip(&torque) {
        if !speeds
            .iter()
            .any(|&x| (x - w).abs() <= 1e-9 * w.abs().max(1.0))
        {
            speeds.push(w);
        }
        if !torques
            .iter()
            .any(|&x| (x - t).abs() <= 1e-9 * t.abs().max(1.0))
        {
            torques.push(t);
        }
    }
    speeds.sort_by(f64::total_cmp);
    torques.sort_by(f64::total_cmp);
    let (nw, nt) = (speeds.len(), torques.len());
    if nw * nt != csv.len() {
        return Err(Error::Csv {
            path: csv.label.clone(),
            line: 1,
            problem: format!(
                "{} rows do not form a full grid of {nw} speeds × {nt} torques; give one row per (speed, torque) node",
                csv.len()
            ),
        });
    }
    let index = |w: f64, t: f64| {
        let i = speeds
            .iter()
            .position(|&x| (x - w).abs() <= 1e-9 * w.abs().max(1.0));
        let j = torques
            .iter()
            .position(|&x| (x - t).abs() <= 1e-9 * t.abs().max(1.0));
        i.zip(j).map(|(i, j)| i * nt + j)
    };
    let grid = |values: &[f64]| -> Result<Vec<f64>> {
        let mut z = vec![f64::NAN; nw * nt];
        for (r, ((&w, &t), &v)) in speed.iter().zip(&torque).zip(values).enumerate() {
            let k = index(w, t).ok_or_else(|| {
                csv.error_at(
                    r,
                    format!("node speed {w} rad/s, torque {t} N·m is not on the grid"),
                )
            })?;
            if !z[k].is_nan() {
                return Err(csv.error_at(
                    r,
                    format!("duplicate node speed {w:.3} rad/s, torque {t} N·m"),
                ));
            }
            z[k] = v;
        }
        Ok(z)
    };
    let fuel = grid(&fuel)?;
    let emissions = match (
        csv.column(&["hc_g_per_s"]),
        csv.column(&["co_g_per_s"]),
        csv.column(&["nox_g_per_s"]),
    ) {
        (Some(h), Some(c), Some(n)) => {
            let kg = |c: usize| -> Result<Vec<f64>> {
                Ok(csv.numbers(c)?.into_iter().map(|g| g / 1000.0).collect())
            };
            Some([grid(&kg(h)?)?, grid(&kg(c)?)?, grid(&kg(n)?)?])
        }
        _ => None,
    };
    Ok(EngineMap {
        speed: speeds,
        torque: torques,
        fuel,
        emissions,
    })
}

/// Reads full-load and closed-throttle torque: `speed_rad_s` (or `speed_rpm`),
/// `max_torque_nm`, and a column starting `closed_throttle_torque` or `min_torque_nm`
/// (zero drag if absent).
pub fn torque_limits(csv: &CsvFile) -> Result<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let c = csv.require(&["speed_rad_s", "speed_rpm"])?;
    let speed = csv.numbers(c)?;
    increasing(csv, c, &speed)?;
    let speed = if csv.header(c).eq_ignore_ascii_case("speed_rpm") {
        speed.into_iter().map(|n| n * RPM).collect()
    } else {
        speed
    };
    let max = csv.numbers(csv.require(&["max_torque_nm"])?)?;
    let min = match csv
        .column(&["min_torque_nm"])
        .or_else(|| csv.column_starting("closed_throttle_torque"))
    {
        Some(c) => csv.numbers(c)?,
        None => vec![0.0; max.len()],
    };
    Ok((speed, max, min))
}

/// Builds an engine from its map and limits files.
pub fn engine(map: &CsvFile, limits: &CsvFile, spec: EngineSpecEdge) -> Result<Engine> {
    let m = engine_map(map)?;
    let (w, tmax, tmin) = torque_limits(limits)?;
    Engine::new(
        m,
        EngineSpec {
            name: spec.name,
            max_torque: (w.clone(), tmax),
            min_torque: (w, tmin),
            idle_speed: spec.idle_speed_rpm * RPM,
            fuel_cut_speed: spec.fuel_cut_speed_rpm * RPM,
            lhv_j_per_kg: spec.lhv_mj_per_kg * 1e6,
            fuel_density_kg_m3: spec.fuel_density_kg_per_l * 1000.0,
            zero_fuel: spec.zero_fuel,
            overrun: spec.overrun,
        },
    )
    .map_err(Error::model(format!("{} / {}", map.label, limits.label)))
}

/// Engine figures in the units a person types.
#[derive(Debug, Clone)]
pub struct EngineSpecEdge {
    /// Name.
    pub name: String,
    /// Idle speed, rpm.
    pub idle_speed_rpm: f64,
    /// Fuel cut-off speed, rpm.
    pub fuel_cut_speed_rpm: f64,
    /// Q_lhv, MJ/kg.
    pub lhv_mj_per_kg: f64,
    /// Density, kg/L.
    pub fuel_density_kg_per_l: f64,
    /// Where the zero-fuel torque comes from.
    pub zero_fuel: emsopt_core::engine::ZeroFuelTorque,
    /// The ECU's throttle in overrun.
    pub overrun: emsopt_core::engine::Overrun,
}

/// A battery table `soc` (fraction or `soc_pct`), `voc_v`, `r_dis_ohm`, `r_chg_ohm`.
pub fn battery_tables(csv: &CsvFile) -> Result<(Table1, Table1, Table1)> {
    let c = csv.require(&["soc", "soc_pct"])?;
    let soc = csv.numbers(c)?;
    increasing(csv, c, &soc)?;
    let pct = csv.header(c).eq_ignore_ascii_case("soc_pct");
    let top = if pct { 100.0 } else { 1.0 };
    if let Some(r) = soc.iter().position(|&x| !(0.0..=top).contains(&x)) {
        return Err(csv.error_at(
            r,
            format!(
                "column '{}': {} is outside 0..{top}; {}",
                csv.header(c),
                soc[r],
                if pct {
                    "SOC in percent runs from 0 to 100"
                } else {
                    "'soc' is a fraction from 0 to 1 (name the column soc_pct if the values are percent)"
                }
            ),
        ));
    }
    let soc = if pct {
        soc.into_iter().map(|p| p / 100.0).collect()
    } else {
        soc
    };
    let t = |cols: &[&str], what: &str| -> Result<Table1> {
        let v = csv.numbers(csv.require(cols)?)?;
        Table1::new(
            &format!("{} {what}", csv.label),
            soc.clone(),
            v,
            OutOfRange::Clamp,
        )
        .map_err(Error::model(csv.label.clone()))
    };
    Ok((
        t(&["voc_v"], "open-circuit voltage")?,
        t(&["r_dis_ohm"], "discharge resistance")?,
        t(&["r_chg_ohm"], "charge resistance")?,
    ))
}

/// Capacity (Ah) of a bundled battery from `battery_scalars.csv`.
pub fn bundled_capacity_ah(scalars: &CsvFile, file: &str) -> Result<f64> {
    bundled_scalar(scalars, file, "capacity_ah")
}

/// Coulombic efficiency of a bundled battery from `battery_scalars.csv`.
pub fn bundled_coulombic_efficiency(scalars: &CsvFile, file: &str) -> Result<f64> {
    bundled_scalar(scalars, file, "coulombic_eff")
}

/// Column `column` of the row of `battery_scalars.csv` that describes `file`.
fn bundled_scalar(scalars: &CsvFile, file: &str, column: &str) -> Result<f64> {
    let f = scalars.require(&["file_in_this_folder"])?;
    let c = scalars.numbers(scalars.require(&[column])?)?;
    (0..scalars.len())
        .find(|&r| file.ends_with(scalars.cell(r, f)))
        .map(|r| c[r])
        .ok_or_else(|| Error::Csv {
            path: scalars.label.clone(),
            line: 1,
            problem: format!("no row for {file}"),
        })
}

/// A battery from its table, capacity, limits and charge acceptance.
pub fn battery(csv: &CsvFile, b: BatteryEdge) -> Result<Battery> {
    let (ocv, r_dis, r_chg) = battery_tables(csv)?;
    let key = "battery.charge_acceptance";
    let charge_acceptance = match &b.acceptance {
        None => None,
        Some((soc_pct, a_per_ah)) => Some(
            Table1::new(
                &format!("{key} (a_per_ah over soc_pct)"),
                soc_pct.iter().map(|p| p / 100.0).collect(),
                a_per_ah.clone(),
                OutOfRange::Clamp,
            )
            .map_err(Error::model(key))?,
        ),
    };
    let bat = Battery {
        name: b.name,
        ocv,
        r_dis,
        r_chg,
        capacity_as: b.table_capacity_ah * 3600.0,
        soc_min: b.soc_min_pct / 100.0,
        soc_max: b.soc_max_pct / 100.0,
        current_min_a: b.current_min_a,
        current_max_a: b.current_max_a,
        charge_acceptance,
        charge_efficiency: b.coulombic_efficiency,
        polarisation: b.polarisation,
    };
    for (key, q) in [
        ("table_capacity_ah", Some(b.table_capacity_ah)),
        ("capacity_ah", b.capacity_ah),
    ] {
        let Some(q) = q else { continue };
        let problem = if q.is_nan() || q <= 0.0 {
            "must be a positive capacity, Ah"
        } else if q > MAX_CAPACITY_AH {
            "too large: at most 10000 Ah (a 12 V starter battery has 30 to 250 Ah)"
        } else {
            continue;
        };
        return Err(Error::model(b.label.clone())(
            emsopt_core::Error::Parameter {
                name: key.into(),
                value: q,
                problem: problem.into(),
            },
        ));
    }
    let (lo, hi) = (b.soc_min_pct, b.soc_max_pct);
    if !((0.0..100.0).contains(&lo) && lo < hi && hi <= 100.0) {
        return Err(Error::model(b.label.clone())(
            emsopt_core::Error::Parameter {
                name: "soc_min_pct / soc_max_pct".into(),
                value: lo,
                problem: "need 0 ≤ soc_min_pct < soc_max_pct ≤ 100".into(),
            },
        ));
    }
    let bat = match b.capacity_ah {
        Some(q) => bat.with_capacity(q * 3600.0),
        None => bat,
    };
    // The scalars are the scenario's keys ([battery], whose name the caller adds); the
    // tables are the file's.
    bat.validate().map_err(|e| match e {
        e @ emsopt_core::Error::Parameter { .. } => Error::model(b.label.clone())(e),
        e => Error::model(csv.label.clone())(e),
    })?;
    Ok(bat)
}

/// Largest battery capacity taken, Ah: far above any 12 V battery, and small enough that
/// every capacity in A·s and every scaled resistance is a finite, positive number.
pub const MAX_CAPACITY_AH: f64 = 10_000.0;

/// Battery figures in the units a person types.
#[derive(Debug, Clone)]
pub struct BatteryEdge {
    /// Name.
    pub name: String,
    /// Where the scalars below come from, for errors (the scenario's label).
    pub label: String,
    /// Capacity the table belongs to, Ah.
    pub table_capacity_ah: f64,
    /// Capacity to resize to, Ah.
    pub capacity_ah: Option<f64>,
    /// SOC limits, %.
    pub soc_min_pct: f64,
    /// SOC limits, %.
    pub soc_max_pct: f64,
    /// Current limits, A (charge negative).
    pub current_min_a: f64,
    /// Current limits, A.
    pub current_max_a: f64,
    /// Coulombic efficiency of charging, (0, 1].
    pub coulombic_efficiency: f64,
    /// The static charge acceptance: SOC points (%) and the accepted charge current at each
    /// (A/Ah); `None`: no static cap.
    pub acceptance: Option<(Vec<f64>, Vec<f64>)>,
    /// The polarisation branch, its resistances for the table's capacity (scaled with the
    /// capacity as the ohmic resistances are).
    pub polarisation: Option<emsopt_core::battery::Polarisation>,
}

/// A measured alternator: efficiency in long format (`speed_rpm`, `current_a`,
/// `efficiency` as a fraction or `efficiency_pct`) and maximum current (`speed_rpm`,
/// `max_current_a`).
pub fn alternator(
    eta: &CsvFile,
    imax: &CsvFile,
    pulley_ratio: f64,
    map_voltage_v: f64,
) -> Result<Alternator> {
    let n = eta.numbers(eta.require(&["speed_rpm"])?)?;
    let i = eta.numbers(eta.require(&["current_a"])?)?;
    let e = match eta.column(&["efficiency"]) {
        Some(c) => eta.numbers(c)?,
        None => eta
            .numbers(eta.require(&["efficiency", "efficiency_pct"])?)?
            .into_iter()
            .map(|p| p / 100.0)
            .collect(),
    };
    let mut speeds: Vec<f64> = n.clone();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    let mut currents: Vec<f64> = i.clone();
    currents.sort_by(f64::total_cmp);
    currents.dedup();
    let nc = currents.len();
    if speeds.len() * nc != eta.len() {
        return Err(Error::Csv {
            path: eta.label.clone(),
            line: 1,
            problem: format!(
                "{} rows do not form a full grid of {} speeds × {nc} currents",
                eta.len(),
                speeds.len()
            ),
        });
    }
    let mut z = vec![f64::NAN; speeds.len() * nc];
    for r in 0..eta.len() {
        let a = speeds.partition_point(|&x| x < n[r]);
        let b = currents.partition_point(|&x| x < i[r]);
        let k = a * nc + b;
        if !z[k].is_nan() {
            return Err(eta.error_at(r, format!("duplicate node {} rpm, {} A", n[r], i[r])));
        }
        z[k] = e[r];
    }
    let efficiency = Table2::new(
        &format!("{} alternator efficiency", eta.label),
        speeds.iter().map(|s| s * RPM).collect(),
        currents,
        z,
        OutOfRange::Clamp,
    )
    .map_err(Error::model(eta.label.clone()))?;
    let wc = imax.require(&["speed_rpm"])?;
    let w = imax.numbers(wc)?;
    increasing(imax, wc, &w)?;
    let c = imax.numbers(imax.require(&["max_current_a"])?)?;
    let max_current = Table1::new(
        &format!("{} alternator maximum current", imax.label),
        w.into_iter().map(|s| s * RPM).collect(),
        c,
        OutOfRange::Clamp,
    )
    .map_err(Error::model(imax.label.clone()))?;
    let drag = Alternator::no_drag(&efficiency).map_err(Error::model(eta.label.clone()))?;
    Alternator::new(
        efficiency,
        max_current,
        drag,
        pulley_ratio,
        map_voltage_v,
        AlternatorSource::Measured(eta.label.clone()),
    )
    .map_err(Error::model(eta.label.clone()))
}

/// A load series `time_s` with `power_w` (drawn at the bus voltage) or `current_a`, not
/// both: the times, the values and how they are drawn.
pub fn load_series(csv: &CsvFile) -> Result<(Vec<f64>, Vec<f64>, Drawn)> {
    let tc = csv.require(&["time_s"])?;
    let t = csv.numbers(tc)?;
    increasing(csv, tc, &t)?;
    let (c, drawn, name) = match (csv.column(&["power_w"]), csv.column(&["current_a"])) {
        (Some(_), Some(_)) => {
            return Err(Error::Csv {
                path: csv.label.clone(),
                line: 1,
                problem: "both power_w and current_a: a load is drawn as a power (W, at the bus voltage) or as a current (A); keep one column".into(),
            })
        }
        (Some(c), None) => (c, Drawn::Power, "power_w"),
        (None, _) => (csv.require(&["current_a", "power_w"])?, Drawn::Current, "current_a"),
    };
    let v = csv.numbers(c)?;
    if let Some(r) = v.iter().position(|&x| x < 0.0) {
        return Err(csv.error_at(
            r,
            format!("{name} {} is negative; loads draw, they are ≥ 0", v[r]),
        ));
    }
    Ok((t, v, drawn))
}
