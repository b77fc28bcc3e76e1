//! The peers' files, read as they come: FASTSim 3's cycle CSV (`time_seconds`,
//! `speed_meters_per_second`, `grade` as a fraction, and columns emsopt does not use, which
//! the provenance names).

use emsopt_core::vehicle::{wheel_energy, Vehicle};
use emsopt_io::scenario::read_cycle;
use std::path::Path;

fn data() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data"))
}

#[test]
fn a_fastsim3_cycle_gives_fastsims_distance() {
    let (c, provenance) = read_cycle("fastsim3_udds.csv", data(), "cycle.source").unwrap();
    assert_eq!(c.time_s.len(), 1370);
    // FASTSim 3.1.0's own `dist_meters[-1]` for this file (tests/data/SOURCES.md).
    let fastsim_m = 11990.433188724952;
    let e = wheel_energy(&Vehicle::default(), &c);
    let rel = (e.distance_m - fastsim_m).abs() / fastsim_m;
    assert!(
        rel <= 1e-9,
        "{} m against FASTSim's {fastsim_m} m",
        e.distance_m
    );
    assert_eq!(c.grade.as_ref().map(Vec::len), Some(1370));
    for col in [
        "pwr_max_charge_watts",
        "temp_amb_air_kelvin",
        "pwr_solar_load_watts",
    ] {
        assert!(provenance.contains(col), "{provenance}");
    }
}

fn cycle_from(text: &str) -> Result<emsopt_core::cycle::Cycle, String> {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("c.csv"), text).unwrap();
    read_cycle("c.csv", d.path(), "cycle.source")
        .map(|(c, _)| c)
        .map_err(|e| e.to_string())
}

#[test]
fn speed_and_grade_columns_are_read_by_the_unit_in_their_name() {
    let kmh = cycle_from("time_s,speed_kmh,grade_pct\n0,0,0\n1,36,5\n2,36,5\n").unwrap();
    let mps =
        cycle_from("time_seconds,speed_meters_per_second,grade\n0,0,0\n1,10,0.05\n2,10,0.05\n")
            .unwrap();
    let mph = cycle_from("time_s,speed_mph\n0,0\n1,22.369362920544\n2,0\n").unwrap();
    assert_eq!(kmh.speed_mps, mps.speed_mps);
    assert_eq!(kmh.grade, mps.grade);
    assert!(
        (mph.speed_mps[1] - 10.0).abs() < 1e-9,
        "{}",
        mph.speed_mps[1]
    );
    let e = cycle_from("time_s,speed_kmh,speed_mps\n0,0,0\n1,36,10\n").unwrap_err();
    assert!(
        e.contains("2 speed columns (speed_kmh, speed_mps)") && e.contains(":1:"),
        "{e}"
    );
    let e = cycle_from("time_s,speed_kmh,grade,grade_pct\n0,0,0,0\n1,36,0,0\n").unwrap_err();
    assert!(e.contains("grade columns"), "{e}");
    let e = cycle_from("time_s,time_seconds,speed_kmh\n0,0,0\n1,1,36\n").unwrap_err();
    assert!(e.contains("time columns"), "{e}");
    let e = cycle_from("t,speed_kmh\n0,0\n1,36\n").unwrap_err();
    assert!(e.contains("'time_s' or 'time_seconds'"), "{e}");
}

/// FASTSim 3.1.0's wheel energies for its 2012 Ford Fusion on this UDDS
/// (tests/data/SOURCES.md gives the command): `veh.state.energy_rr_joules` and
/// `energy_drag_joules` after `SimDrive.run()`.
const FASTSIM_RR_J: f64 = 1352485.972394486;
const FASTSIM_DRAG_J: f64 = 1283944.2703520344;

#[test]
fn a_fastsim3_vehicle_gives_fastsims_rolling_resistance_and_the_exact_drag() {
    let path = data().join("fastsim3_2012_ford_fusion.yaml");
    let (v, note) = emsopt_io::scenario::read_vehicle_file(&path).unwrap();
    let note = note.expect("a peer's file has a note");
    assert_eq!(v.mass_kg, 1644.2724500334996);
    assert_eq!(
        v.resistance,
        emsopt_core::vehicle::Resistance::Body {
            drag_coefficient: 0.393,
            frontal_area_m2: 2.12,
            rolling_resistance: 0.007
        }
    );
    assert_eq!(v.wheel_radius_m, 0.326);
    assert_eq!(
        v.rotating_inertia_kgm2,
        4.0 * 0.82,
        "per wheel × num_wheels"
    );
    // What emsopt does not use is named; what it reads is not.
    for unused in [
        "pt_type",
        "pwr_aux_base_watts",
        "chassis.cg_height_meters",
        "chassis.drive_type",
    ] {
        assert!(note.contains(unused), "{note}");
    }
    assert!(!note.contains("chassis.drag_coef"), "{note}");

    let (c, _) = read_cycle("fastsim3_udds.csv", data(), "cycle.source").unwrap();
    let e = wheel_energy(&v, &c);
    let rel = |a: f64, b: f64| (a - b).abs() / b;
    assert!(
        rel(e.rolling_j, FASTSIM_RR_J) <= 0.005,
        "rolling {} J against FASTSim's {FASTSIM_RR_J} J",
        e.rolling_j
    );
    // The exact integral of ½·ρ·C_d·A·v³ over the piecewise-linear trace.
    let k = 0.5 * v.air_density_kgm3 * 0.393 * 2.12;
    let exact: f64 = (0..c.len() - 1)
        .map(|i| {
            let (a, b) = (c.speed_mps[i], c.speed_mps[i + 1]);
            k * (c.time_s[i + 1] - c.time_s[i]) * (a + b) * (a * a + b * b) / 4.0
        })
        .sum();
    assert!(
        rel(e.drag_j, exact) <= 0.005,
        "drag {} J against the exact {exact} J",
        e.drag_j
    );
    // FASTSim's own drag is lower by its air density: during a run at its default
    // conditions it prices drag at ρ = 1.172848 kg/m³ (its `pwr_drag_watts` over
    // ½·C_d·A·v̄³ is that value at every step), emsopt at 1.2 kg/m³.
    assert!(
        rel(e.drag_j * 1.172848 / 1.2, FASTSIM_DRAG_J) <= 1e-4,
        "{}",
        e.drag_j
    );
}

fn vehicle_err(name: &str, text: &str) -> String {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join(name);
    std::fs::write(&p, text).unwrap();
    emsopt_io::scenario::read_vehicle_file(&p)
        .map(|_| ())
        .unwrap_err()
        .to_string()
}

#[test]
fn a_fastsim3_vehicle_that_emsopt_cannot_read_says_why() {
    let fusion = std::fs::read_to_string(data().join("fastsim3_2012_ford_fusion.yaml")).unwrap();
    let e = vehicle_err(
        "v.yaml",
        &fusion.replace("mass_kilograms: 1644.2724500334996", "mass_kilograms: ~"),
    );
    assert!(
        e.contains("v.yaml")
            && e.contains("`mass_kilograms` is null")
            && e.contains("set `mass_kilograms`"),
        "{e}"
    );
    let e = vehicle_err(
        "v.yml",
        &fusion.replace("drag_coef: 0.393", "drag_coef: low"),
    );
    assert!(e.contains("`chassis.drag_coef` is the text 'low'"), "{e}");
    let e = vehicle_err("v.yaml", "name: x\nmass_kilograms: 1000\n");
    assert!(e.contains("no `chassis` mapping"), "{e}");
    let e = vehicle_err("v.yaml", "chassis: [1, 2\n");
    assert!(e.contains("not YAML") && e.contains("line"), "{e}");
    let e = vehicle_err(
        "v.yaml",
        &fusion.replace("wheel_radius_meters: 0.326", "wheel_radius_meters: -0.3"),
    );
    assert!(e.contains("wheel_radius_m") && e.contains("-0.3"), "{e}");
}

/// Coast-down coefficients in a vehicle TOML: at a constant speed the road load is
/// `f0 + f1·v + f2·v²` (v in km/h), booked as rolling (f0, f1) and drag (f2).
#[test]
fn coast_down_coefficients_give_the_road_load_they_state() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("car.toml");
    std::fs::write(
        &p,
        "mass_kg = 1500.0\nf0_n = 120.0\nf1_n_per_kmh = 0.5\nf2_n_per_kmh2 = 0.03\n",
    )
    .unwrap();
    let (v, note) = emsopt_io::scenario::read_vehicle_file(&p).unwrap();
    assert_eq!(note, None);
    assert!(
        matches!(
            v.resistance,
            emsopt_core::vehicle::Resistance::CoastDown { .. }
        ),
        "the body's figures are not taken from the default"
    );
    // 50 km/h for 100 s.
    let c = cycle_from("time_s,speed_kmh\n0,50\n100,50\n").unwrap();
    let e = wheel_energy(&v, &c);
    let dist = 50.0 / 3.6 * 100.0;
    assert!((e.distance_m - dist).abs() < 1e-9);
    assert!(
        (e.rolling_j - (120.0 + 0.5 * 50.0) * dist).abs() < 1e-6 * e.rolling_j,
        "{}",
        e.rolling_j
    );
    assert!(
        (e.drag_j - 0.03 * 2500.0 * dist).abs() < 1e-6 * e.drag_j,
        "{}",
        e.drag_j
    );
    // Both families, or one incomplete, is an error that names the keys and the rule.
    std::fs::write(
        &p,
        "f0_n = 120.0\nf1_n_per_kmh = 0.5\nf2_n_per_kmh2 = 0.03\ndrag_coefficient = 0.3\n",
    )
    .unwrap();
    let e = emsopt_io::scenario::read_vehicle_file(&p)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("car.toml")
            && e.contains("f0_n")
            && e.contains("drag_coefficient")
            && e.contains("keep one family"),
        "{e}"
    );
    std::fs::write(&p, "f0_n = 120.0\nf1_n_per_kmh = 0.5\n").unwrap();
    let e = emsopt_io::scenario::read_vehicle_file(&p)
        .unwrap_err()
        .to_string();
    assert!(e.contains("f2_n_per_kmh2' missing"), "{e}");
    std::fs::write(
        &p,
        "f0_n = 120.0\nf1_n_per_kmh = 0.5\nf2_n_per_kmh2 = -0.03\n",
    )
    .unwrap();
    let e = emsopt_io::scenario::read_vehicle_file(&p)
        .unwrap_err()
        .to_string();
    assert!(e.contains("f2_n_per_kmh2") && e.contains("-0.03"), "{e}");
}

/// In a scenario, coast-down coefficients replace the default's body figures; a sweep's
/// value for one family's key replaces the other family.
#[test]
fn a_scenario_takes_coast_down_coefficients_in_place_of_the_body() {
    use emsopt_io::scenario::Scenario;
    let s = Scenario::parse(
        "s.toml",
        "[vehicle]\nf0_n = 100.0\nf1_n_per_kmh = 0.0\nf2_n_per_kmh2 = 0.04\n",
    )
    .unwrap();
    assert_eq!(
        (s.vehicle.f0_n, s.vehicle.rolling_resistance),
        (Some(100.0), None)
    );
    let shown = s.to_toml();
    assert!(
        shown.contains("f0_n = 100.0") && !shown.contains("drag_coefficient"),
        "{shown}"
    );
    assert!(
        Scenario::parse("again.toml", &shown).unwrap() == s,
        "the printed scenario reads back"
    );
    s.build("s.toml", Path::new(".")).unwrap();
    let e = Scenario::parse("s.toml", "[vehicle]\nf0_n = 100.0\nf1_n_per_kmh = 0.0\nf2_n_per_kmh2 = 0.04\nrolling_resistance = 0.01\n")
        .unwrap()
        .build("s.toml", Path::new("."))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("vehicle.f0_n") && e.contains("rolling_resistance"),
        "{e}"
    );
    // A sweep's value for a body figure on a coast-down base: the coast-down family goes,
    // so the body family must then be complete.
    let swept = s
        .with_values(
            "sweep",
            &[("vehicle.drag_coefficient".into(), toml::Value::Float(0.3))],
        )
        .unwrap();
    assert_eq!(
        (swept.vehicle.drag_coefficient, swept.vehicle.f0_n),
        (Some(0.3), None)
    );
    let e = swept
        .build("sweep", Path::new("."))
        .unwrap_err()
        .to_string();
    assert!(e.contains("frontal_area_m2' missing"), "{e}");
    // And the default's body figures give way to a swept coast-down coefficient.
    let d = Scenario::default()
        .with_values(
            "sweep",
            &[("vehicle.f0_n".into(), toml::Value::Float(90.0))],
        )
        .unwrap();
    assert_eq!(
        (d.vehicle.f0_n, d.vehicle.drag_coefficient),
        (Some(90.0), None)
    );
}
