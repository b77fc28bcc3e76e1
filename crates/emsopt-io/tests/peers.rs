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
