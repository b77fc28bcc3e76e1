//! The `emsopt` program driven as a user would: the default run, and every kind of bad
//! input giving a clear error (file, line or field, value), a non-zero exit and no panic.

use std::path::Path;
use std::process::{Command, Output};

fn emsopt(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_emsopt"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the emsopt binary runs")
}

fn write(dir: &Path, name: &str, text: &str) {
    std::fs::write(dir.join(name), text).unwrap();
}

/// Runs, expects failure, returns stderr; checks there is no panic.
fn fails(args: &[&str], dir: &Path) -> String {
    let out = emsopt(args, dir);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        !out.status.success(),
        "expected failure for {args:?}; stdout {}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert!(!err.contains("panicked"), "panic for {args:?}: {err}");
    assert!(err.starts_with("error: "), "{err}");
    err
}

/// Runs emsopt, asserts it succeeds, and returns its standard output.
fn succeeds(args: &[&str], dir: &Path) -> String {
    let out = emsopt(args, dir);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn must_contain(err: &str, parts: &[&str]) {
    for p in parts {
        assert!(err.contains(p), "'{p}' missing from: {err}");
    }
}

const GOOD_CYCLE: &str = "time_s,speed_kmh\n0,0\n1,5\n2,10\n3,10\n4,0\n";

#[test]
fn default_run_prints_table_1_and_writes_outputs() {
    let d = tempfile::tempdir().unwrap();
    std::fs::create_dir(d.path().join("res")).unwrap();
    let out = emsopt(&["run", "--json", "--out", "res"], d.path());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["cycle"], "artemis_rural_road");
    let names: Vec<&str> = j["strategies"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["BL1", "OPTI1", "RT1", "BL2", "OPTI2", "RT2"]);
    assert_eq!(j["strategies"][4]["converged"], true);
    for s in j["strategies"].as_array().unwrap() {
        for k in [
            "fuel_g",
            "delta_soc_pct",
            "fuel_corrected_g",
            "solve_time_ms",
        ] {
            assert!(s[k].as_f64().unwrap().is_finite(), "{k}");
        }
        let case2 = s["name"].as_str().unwrap().ends_with('2');
        assert_eq!(s["case"], if case2 { 2 } else { 1 });
        assert_eq!(s["delta_soc_sc_pct"].is_null(), !case2);
        assert_eq!(s["time_at_supercap_limits_s"].is_null(), !case2);
    }
    let ts2 = std::fs::read_to_string(d.path().join("res/timeseries_RT2.csv")).unwrap();
    let h2 = ts2.lines().next().unwrap();
    for col in [
        "dcdc_current_a",
        "supercap_voltage_v",
        "soc_sc_pct",
        "lambda2_j_per_v",
    ] {
        assert!(h2.split(',').any(|h| h == col), "{col}");
    }
    let ncol = h2.split(',').count();
    assert!(ts2.lines().skip(1).all(|l| l.split(',').count() == ncol));
    let opti = &j["strategies"][1];
    assert!(opti["iterations"].as_u64().unwrap() > 0);
    assert!(opti["lambda_j"].as_f64().unwrap() < 0.0);
    assert!(d.path().join("res/summary.json").exists());
    let ts = std::fs::read_to_string(d.path().join("res/timeseries_OPTI1.csv")).unwrap();
    let header = ts.lines().next().unwrap();
    for col in [
        "time_s",
        "speed_kmh",
        "gear",
        "engine_speed_rpm",
        "engine_torque_nm",
        "alternator_current_a",
        "alternator_torque_nm",
        "battery_current_a",
        "battery_voltage_v",
        "soc_pct",
        "lambda_j",
        "s",
        "fuel_rate_gps",
        "hamiltonian_w",
    ] {
        assert!(header.split(',').any(|h| h == col), "{col}");
    }
    assert_eq!(ts.lines().count(), 1082);
    // The figures and the report.
    for f in [
        "report.html",
        "soc.svg",
        "soc.png",
        "fuel.svg",
        "voltages.png",
    ] {
        assert!(d.path().join("res").join(f).exists(), "{f}");
    }
    // No temporary file is left behind.
    for e in std::fs::read_dir(d.path().join("res")).unwrap() {
        assert!(!e.unwrap().file_name().to_string_lossy().contains(".tmp"));
    }
}

#[test]
fn energy_of_a_bundled_cycle() {
    let d = tempfile::tempdir().unwrap();
    let out = emsopt(
        &["energy", "--cycle", "artemis_rural_road", "--json"],
        d.path(),
    );
    assert!(out.status.success());
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["duration_s"], 1081.0);
    assert!((j["distance_km"].as_f64().unwrap() - 17.272).abs() < 0.001);
    for k in ["traction_kj", "drag_kj", "rolling_kj", "braking_kj"] {
        assert!(j[k].as_f64().unwrap() > 0.0);
    }
    write(
        d.path(),
        "v.toml",
        "mass_kg = 1500\ndrag_coefficient = 0.3\n",
    );
    let out = emsopt(
        &[
            "energy",
            "--cycle",
            "artemis_rural_road",
            "--vehicle",
            "v.toml",
            "--json",
        ],
        d.path(),
    );
    let k: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(k["rolling_kj"].as_f64().unwrap() > j["rolling_kj"].as_f64().unwrap());
}

#[test]
fn scenario_show_prints_a_scenario_that_runs() {
    let d = tempfile::tempdir().unwrap();
    let out = emsopt(&["scenario", "show"], d.path());
    assert!(out.status.success());
    write(d.path(), "s.toml", &String::from_utf8_lossy(&out.stdout));
    let again = emsopt(&["scenario", "show", "s.toml"], d.path());
    assert_eq!(out.stdout, again.stdout);
}

#[test]
fn missing_column() {
    let d = tempfile::tempdir().unwrap();
    write(d.path(), "c.csv", "time_s,velocity\n0,0\n1,1\n");
    let e = fails(&["energy", "--cycle", "c.csv"], d.path());
    must_contain(
        &e,
        &[
            "c.csv:1",
            "missing column 'speed_kmh' or 'speed_mps' or 'speed_meters_per_second' or 'speed_mph'",
            "velocity",
        ],
    );
}

#[test]
fn non_numeric_cell() {
    let d = tempfile::tempdir().unwrap();
    write(d.path(), "c.csv", "time_s,speed_kmh\n0,0\n1,fast\n");
    let e = fails(&["energy", "--cycle", "c.csv"], d.path());
    must_contain(&e, &["c.csv:3", "speed_kmh", "'fast'"]);
}

#[test]
fn decreasing_time() {
    let d = tempfile::tempdir().unwrap();
    write(d.path(), "c.csv", "time_s,speed_kmh\n0,0\n2,1\n1,2\n");
    let e = fails(&["energy", "--cycle", "c.csv"], d.path());
    must_contain(&e, &["c.csv:4", "time_s 1 does not increase"]);
}

#[test]
fn negative_speed() {
    let d = tempfile::tempdir().unwrap();
    write(d.path(), "c.csv", "time_s,speed_kmh\n0,0\n1,-3\n");
    let e = fails(&["energy", "--cycle", "c.csv"], d.path());
    must_contain(&e, &["c.csv:3", "negative speed -3"]);
}

#[test]
fn gear_out_of_range() {
    let d = tempfile::tempdir().unwrap();
    write(
        d.path(),
        "c.csv",
        "time_s,speed_kmh,gear\n0,0,0\n1,5,1\n2,9,7\n",
    );
    let e = fails(&["energy", "--cycle", "c.csv"], d.path());
    must_contain(&e, &["c.csv:4", "gear 7 is out of range"]);
}

#[test]
fn nan_in_a_map() {
    let d = tempfile::tempdir().unwrap();
    write(d.path(), "c.csv", GOOD_CYCLE);
    write(
        d.path(),
        "map.csv",
        "speed_rpm,torque_nm,fuel_g_per_s\n1000,0,0.1\n1000,100,1.0\n6000,0,0.5\n6000,100,NaN\n",
    );
    write(
        d.path(),
        "lim.csv",
        "speed_rpm,max_torque_nm,min_torque_nm\n1000,100,-10\n6000,100,-40\n",
    );
    write(d.path(), "s.toml", "[cycle]\nsource = \"c.csv\"\n[engine]\nsource = \"map.csv\"\ntorque_limits = \"lim.csv\"\n");
    let e = fails(&["run", "s.toml"], d.path());
    must_contain(&e, &["map.csv:5", "fuel_g_per_s", "'NaN'"]);
}

#[test]
fn non_increasing_axis() {
    let d = tempfile::tempdir().unwrap();
    write(
        d.path(),
        "bat.csv",
        "soc,voc_V,r_dis_ohm,r_chg_ohm\n0,11.8,0.02,0.02\n0.5,12.4,0.01,0.01\n0.5,12.8,0.01,0.01\n",
    );
    write(
        d.path(),
        "s.toml",
        "[battery]\nsource = \"bat.csv\"\ntable_capacity_ah = 60\ncoulombic_efficiency = 0.9\n",
    );
    let e = fails(&["run", "s.toml"], d.path());
    must_contain(&e, &["bat.csv:4", "column 'soc': 0.5 does not increase"]);
}

#[test]
fn battery_file_needs_its_coulombic_efficiency_and_a_sound_acceptance() {
    let d = tempfile::tempdir().unwrap();
    write(
        d.path(),
        "bat.csv",
        "soc,voc_V,r_dis_ohm,r_chg_ohm\n0,11.8,0.02,0.02\n1,12.8,0.01,0.01\n",
    );
    for (toml, parts) in [
        (
            "[battery]\nsource = \"bat.csv\"\ntable_capacity_ah = 60\n",
            &["battery.coulombic_efficiency", "0.9"][..],
        ),
        (
            "[battery]\ncoulombic_efficiency = 1.2\n",
            &["battery.coulombic_efficiency", "1.2", "(0, 1]"][..],
        ),
        (
            "[battery.charge_acceptance]\nenabled = true\nsoc_pct = [0, 50, 100]\na_per_ah = [0.5, -0.1, 0.1]\n",
            &["battery.charge_acceptance", "-0.1", "≥ 0"][..],
        ),
        (
            "[battery.charge_acceptance]\nenabled = true\nsoc_pct = [0, 100]\na_per_ah = [0.5, 0.4, 0.1]\n",
            &["battery.charge_acceptance"][..],
        ),
        // Values of a part that is switched off would do nothing: refused, naming the switch.
        (
            "[battery.charge_acceptance]\na_per_ah = [0.8, 0.8, 0.65, 0.5, 0.35, 0.2, 0.1]\n",
            &["battery.charge_acceptance", "enabled = false", "enabled = true"][..],
        ),
        (
            "[battery.polarisation]\nenabled = false\ntau_s = 3.0\n",
            &["battery.polarisation", "enabled = false"][..],
        ),
        (
            "[alternator]\nregulated = false\nregulator_max_v = 14.5\n",
            &["regulator_max_v", "regulated = false"][..],
        ),
    ] {
        write(d.path(), "s.toml", toml);
        let e = fails(&["run", "s.toml"], d.path());
        must_contain(&e, parts);
    }
    // A partial section keeps the other key's default.
    write(
        d.path(),
        "s.toml",
        "[battery.charge_acceptance]\nenabled = true\na_per_ah = [0.8, 0.8, 0.65, 0.5, 0.35, 0.2, 0.1]\n",
    );
    let shown = succeeds(&["scenario", "show", "s.toml"], d.path());
    assert!(
        shown.contains("soc_pct = [0.0, 50.0, 60.0, 70.0, 80.0, 90.0, 100.0]"),
        "{shown}"
    );
}

#[test]
fn unknown_scenario_key() {
    let d = tempfile::tempdir().unwrap();
    write(
        d.path(),
        "s.toml",
        "name = \"x\"\n[battery]\ncapacity_ahh = 70\n",
    );
    let e = fails(&["run", "s.toml"], d.path());
    must_contain(&e, &["s.toml", "line 3", "capacity_ahh", "capacity_ah"]);
}

#[test]
fn cycle_the_engine_cannot_follow() {
    let d = tempfile::tempdir().unwrap();
    write(
        d.path(),
        "c.csv",
        "time_s,speed_kmh\n0,0\n1,40\n2,80\n3,80\n",
    );
    write(d.path(), "s.toml", "[cycle]\nsource = \"c.csv\"\n");
    let e = fails(&["run", "s.toml"], d.path());
    must_contain(&e, &["cycle 'c'", "t = 0 s", "N·m", "engine gives at most"]);
}

#[test]
fn unknown_bundled_name_and_missing_file() {
    let d = tempfile::tempdir().unwrap();
    let e = fails(&["energy", "--cycle", "artemis"], d.path());
    must_contain(&e, &["artemis_rural_road", "'artemis'"]);
    let e = fails(&["run", "nope.toml"], d.path());
    must_contain(&e, &["nope.toml", "cannot read"]);
}

#[test]
fn output_folder_problems_are_reported_before_any_work() {
    let d = tempfile::tempdir().unwrap();
    write(d.path(), "file.txt", "x");
    let e = fails(&["run", "--out", "file.txt"], d.path());
    must_contain(&e, &["file.txt", "output folder"]);
    let e = fails(&["run", "--out", "file.txt/sub"], d.path());
    must_contain(&e, &["file.txt/sub", "cannot create the output folder"]);
}

#[test]
fn a_run_writes_its_outputs_together_and_only_its_own() {
    let d = tempfile::tempdir().unwrap();
    // --out creates the folder, parents too.
    write(
        d.path(),
        "two.toml",
        "[strategies]\nrun = [\"BL1\", \"RT1\"]\n",
    );
    succeeds(
        &["run", "two.toml", "--out", "a/b/out", "--no-report"],
        d.path(),
    );
    let out = d.path().join("a/b/out");
    assert!(out.join("timeseries_RT1.csv").exists() && out.join("summary.json").exists());
    write(&out, "mine.txt", "a user's own file");
    // A second run into the same folder with fewer strategies: the previous run's RT1
    // series goes (it would pass for this run's), the user's file stays.
    write(d.path(), "one.toml", "[strategies]\nrun = [\"BL1\"]\n");
    succeeds(
        &["run", "one.toml", "--out", "a/b/out", "--no-report"],
        d.path(),
    );
    assert!(!out.join("timeseries_RT1.csv").exists());
    assert!(out.join("timeseries_BL1.csv").exists() && out.join("mine.txt").exists());
    // A run that fails before its end leaves the folder as it was, and no staging behind.
    let before = std::fs::read(out.join("summary.json")).unwrap();
    write(d.path(), "bad.toml", "[battery]\ncapacity_ah = -1\n");
    fails(&["run", "bad.toml", "--out", "a/b/out"], d.path());
    assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), before);
    for e in std::fs::read_dir(&out).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(
            !name.contains("staging") && !name.contains(".tmp"),
            "{name} left behind"
        );
    }
}

#[test]
fn one_strategy_failing_keeps_the_others_results() {
    let d = tempfile::tempdir().unwrap();
    // DP2 refuses the alternator rate limit; BL1 and RT1 run and are written.
    write(
        d.path(),
        "s.toml",
        "[alternator]\ncurrent_rate_limit_a_per_s = 10.0\n[battery.polarisation]\nenabled = false\n[strategies]\nrun = [\"BL1\", \"DP2\", \"RT1\"]\n",
    );
    let out = emsopt(
        &["run", "s.toml", "--out", "o", "--no-report", "--json"],
        d.path(),
    );
    assert!(!out.status.success(), "a failed strategy must fail the run");
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let names: Vec<&str> = j["strategies"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["BL1", "RT1"]);
    assert_eq!(j["failed"][0]["name"], "DP2");
    assert!(j["failed"][0]["error"]
        .as_str()
        .unwrap()
        .contains("rate limit"));
    must_contain(
        &String::from_utf8_lossy(&out.stderr),
        &["1 of 3 strategies failed", "DP2"],
    );
    assert!(d.path().join("o/timeseries_RT1.csv").exists());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.path().join("o/summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["failed"][0]["name"], "DP2");
}

#[test]
fn runs_are_deterministic_across_runs_and_thread_counts() {
    // Everything but the timing fields (named *_ms) is the same bit for bit, and so are the
    // time series; with DP1, whose state sweep runs on the thread pool.
    let d = tempfile::tempdir().unwrap();
    let strip = |v: &mut serde_json::Value| {
        fn walk(v: &mut serde_json::Value) {
            match v {
                serde_json::Value::Object(m) => {
                    m.retain(|k, _| !k.ends_with("_ms"));
                    m.values_mut().for_each(walk);
                }
                serde_json::Value::Array(a) => a.iter_mut().for_each(walk),
                _ => {}
            }
        }
        walk(v);
    };
    // DP1 over SOC × the polarisation (the default plant's), on a small grid.
    write(d.path(), "s.toml", "[strategies]\nrun = [\"BL1\", \"OPTI1\", \"RT1\", \"DP1\", \"BL2\", \"RT2\"]\n[strategies.dp_polarised]\nsoc_points = 11\npolarisation_points = 4\ncontrol_points = 7\n");
    let mut outs = Vec::new();
    for (i, threads) in ["1", "2", "2"].iter().enumerate() {
        let dir = format!("o{i}");
        std::fs::create_dir(d.path().join(&dir)).unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_emsopt"))
            .args(["run", "s.toml", "--json", "--out", &dir])
            .env("RAYON_NUM_THREADS", threads)
            .current_dir(d.path())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8(out.stdout).unwrap();
        // serde_json writes a non-finite f64 as null: every fuel figure must be a number.
        let j: serde_json::Value = serde_json::from_str(&text).unwrap();
        for st in j["strategies"].as_array().unwrap() {
            for k in [
                "fuel_g",
                "fuel_corrected_g",
                "delta_soc_pct",
                "energy_balance_residual",
            ] {
                assert!(
                    st[k].as_f64().is_some_and(f64::is_finite),
                    "{k} of {}",
                    st["name"]
                );
            }
        }
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        strip(&mut v);
        outs.push((v, dir));
    }
    for (v, dir) in &outs[1..] {
        assert_eq!(*v, outs[0].0);
        for f in ["soc.svg", "costate.svg", "fuel.svg", "soc.png"] {
            let a = std::fs::read(d.path().join(&outs[0].1).join(f)).unwrap();
            let b = std::fs::read(d.path().join(dir).join(f)).unwrap();
            assert!(a == b, "{f} differs");
        }
        for name in ["BL1", "OPTI1", "RT1", "DP1", "BL2", "RT2"] {
            let f = format!("timeseries_{name}.csv");
            let a = std::fs::read(d.path().join(&outs[0].1).join(&f)).unwrap();
            let b = std::fs::read(d.path().join(dir).join(&f)).unwrap();
            assert!(a == b, "{f} differs");
            let text = String::from_utf8_lossy(&a);
            let bad = text.lines().skip(1).flat_map(|l| l.split(',')).any(|c| {
                c.parse::<f64>().is_ok_and(|v| !v.is_finite()) || c.eq_ignore_ascii_case("nan")
            });
            assert!(!bad, "{f} has a non-finite cell");
        }
    }
}

#[test]
fn an_interrupted_run_leaves_no_summary() {
    let d = tempfile::tempdir().unwrap();
    std::fs::create_dir(d.path().join("out")).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_emsopt"))
        .args(["run", "--with-dp", "--out", "out"])
        .current_dir(d.path())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(300));
    child.kill().unwrap();
    let _ = child.wait();
    // Killed while DP was still running: nothing was written, least of all a partial summary.
    assert!(!d.path().join("out/summary.json").exists());
    for e in std::fs::read_dir(d.path().join("out")).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(
            !name.ends_with(".json") && !name.ends_with(".csv"),
            "{name}"
        );
    }
}

#[test]
fn the_vehicle_can_come_from_a_file() {
    let d = tempfile::tempdir().unwrap();
    write(
        d.path(),
        "car.toml",
        "mass_kg = 1400.0\ndrag_coefficient = 0.30\n",
    );
    write(
        d.path(),
        "s.toml",
        "vehicle_file = \"car.toml\"\n[strategies]\nrun = [\"BL1\"]\n",
    );
    let shown = succeeds(&["scenario", "show", "s.toml"], d.path());
    assert!(
        shown.contains("mass_kg = 1400.0") && shown.contains("drag_coefficient = 0.3"),
        "{shown}"
    );
    assert!(!shown.contains("vehicle_file"));
    let heavy = emsopt(&["run", "s.toml", "--json"], d.path());
    let base = emsopt(&["run", "--json"], d.path());
    let f = |o: &Output| {
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()["strategies"][0]["fuel_g"]
            .as_f64()
            .unwrap()
    };
    assert!(f(&heavy) > f(&base));
    write(d.path(), "bad.toml", "vehicle_file = \"nope.toml\"\n");
    let e = fails(&["run", "bad.toml"], d.path());
    must_contain(&e, &["nope.toml", "vehicle_file"]);
}

#[test]
fn plot_draws_columns_of_time_series_files() {
    let d = tempfile::tempdir().unwrap();
    write(
        d.path(),
        "timeseries_RT1.csv",
        "time_s,soc_pct,alternator_current_a\n0,80,10\n1,80.2,50\n2,80.1,0\n",
    );
    write(
        d.path(),
        "timeseries_BL1.csv",
        "time_s,soc_pct,alternator_current_a\n0,80,40\n1,79.9,40\n2,79.8,41\n",
    );
    let out = emsopt(
        &[
            "plot",
            "timeseries_RT1.csv",
            "timeseries_BL1.csv",
            "--y",
            "soc_pct",
            "--y",
            "alternator_current_a",
            "--out",
            "p.png",
        ],
        d.path(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let png = std::fs::read(d.path().join("p.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let out = emsopt(&["plot", "timeseries_RT1.csv", "--y", "soc_pct"], d.path());
    assert!(out.status.success());
    let svg = std::fs::read_to_string(d.path().join("timeseries_RT1_soc_pct.svg")).unwrap();
    assert!(svg.contains("soc [%]"));
    let e = fails(&["plot", "timeseries_RT1.csv", "--y", "speed"], d.path());
    must_contain(&e, &["timeseries_RT1.csv", "no column `speed`", "soc_pct"]);
    let e = fails(
        &[
            "plot",
            "timeseries_RT1.csv",
            "--y",
            "soc_pct",
            "--out",
            "p.pdf",
        ],
        d.path(),
    );
    must_contain(&e, &["p.pdf", ".svg or .png"]);
    let e = fails(&["plot", "missing.csv", "--y", "soc_pct"], d.path());
    must_contain(&e, &["missing.csv", "cannot read"]);
}

fn jsonl_keys(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap_or_default()
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .map(|v| v["point"].as_str().unwrap().to_string())
        .collect()
}

/// Holds that `dir/results.parquet` is `dir/results.csv` value for value: the same columns,
/// the same rows, each cell the CSV's number (to the bit), text or emptiness, with the
/// numbers in numeric columns. Returns the number of rows.
fn parquet_equals_csv(dir: &Path) -> usize {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;
    let mut csv = csv::Reader::from_path(dir.join("results.csv")).unwrap();
    let head: Vec<String> = csv.headers().unwrap().iter().map(String::from).collect();
    let file = std::fs::File::open(dir.join("results.parquet")).unwrap();
    let reader = SerializedFileReader::new(file).unwrap();
    let names: Vec<String> = reader
        .metadata()
        .file_metadata()
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name().to_string())
        .collect();
    assert_eq!(names, head);
    let mut rows = 0;
    let mut parquet_rows = reader.get_row_iter(None).unwrap();
    for (i, rec) in csv.records().enumerate() {
        let rec = rec.unwrap();
        let row = parquet_rows
            .next()
            .unwrap_or_else(|| panic!("the Parquet file ends before CSV row {i}"))
            .unwrap();
        for ((name, field), cell) in row.get_column_iter().zip(rec.iter()) {
            let same = match field {
                Field::Null => cell.is_empty(),
                Field::Str(s) => s == cell,
                Field::Long(v) => cell.parse::<i64>() == Ok(*v),
                Field::Double(v) => cell.parse::<f64>().map(f64::to_bits) == Ok(v.to_bits()),
                Field::Bool(b) => cell == b.to_string(),
                other => panic!("column {name}: an unexpected Parquet type {other:?}"),
            };
            assert!(
                same,
                "row {i}, column {name}: CSV '{cell}', Parquet {field:?}"
            );
            // A number is stored as one.
            if !cell.is_empty() && cell.parse::<f64>().is_ok() && name != "point" {
                assert!(
                    matches!(field, Field::Long(_) | Field::Double(_)),
                    "row {i}, column {name}: the number {cell} is stored as {field:?}"
                );
            }
        }
        rows += 1;
    }
    assert!(
        parquet_rows.next().is_none(),
        "the Parquet file has more rows"
    );
    rows
}

#[test]
fn a_killed_sweep_resumes_and_loses_only_points_in_flight() {
    let d = tempfile::tempdir().unwrap();
    let caps: Vec<String> = (0..100).map(|i| (30 + i).to_string()).collect();
    write(
        d.path(),
        "s.toml",
        &format!(
            "strategies = [\"BL1\", \"RT1\"]\n[axes]\n\"battery.capacity_ah\" = [{}]\n\"loads.aux.current_a\" = [40.0, 55.0]\n",
            caps.join(", ")
        ),
    );
    let results = d.path().join("s_sweep/results.jsonl");
    let mut child = Command::new(env!("CARGO_BIN_EXE_emsopt"))
        .args(["sweep", "s.toml"])
        .current_dir(d.path())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while jsonl_keys(&results).len() < 5 && t0.elapsed().as_secs() < 120 {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let before = jsonl_keys(&results);
    assert!(
        before.len() >= 5 && before.len() < 200,
        "{} done when killed",
        before.len()
    );
    // As a power loss might: a line cut short.
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(&results)
        .unwrap();
    std::io::Write::write_all(&mut f, b"{\"point_index\": 3, \"poi").unwrap();
    drop(f);
    let out = emsopt(&["sweep", "s.toml"], d.path());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains(&format!("skipped {} already done", before.len())),
        "{text}"
    );
    let after = jsonl_keys(&results);
    assert_eq!(after.len(), 200);
    let unique: std::collections::BTreeSet<&String> = after.iter().collect();
    assert_eq!(unique.len(), 200, "no point twice");
    assert!(before.iter().all(|k| unique.contains(k)));
    let csv = std::fs::read_to_string(d.path().join("s_sweep/results.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 200 * 2);
    assert!(csv
        .lines()
        .next()
        .unwrap()
        .starts_with("point_index,point,battery.capacity_ah,loads.aux.current_a,name,"));
    // A third run has nothing to do.
    let out = emsopt(&["sweep", "s.toml"], d.path());
    assert!(String::from_utf8_lossy(&out.stdout).contains("ran 0"));
}

#[test]
fn shards_merge_into_the_whole_sweep_and_gaps_are_reported() {
    let d = tempfile::tempdir().unwrap();
    write(
        d.path(),
        "s.toml",
        "strategies = [\"BL1\", \"RT1\"]\n[axes]\n\"battery.capacity_ah\" = [40, 60, 80]\n\"cycle.source\" = [\"nedc\", \"artemis_rural_road\"]\n",
    );
    for k in 1..=3 {
        let out = emsopt(&["sweep", "s.toml", "--shard", &format!("{k}/3")], d.path());
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(
            jsonl_keys(
                &d.path()
                    .join(format!("s_sweep_shard{k}-of-3/results.jsonl"))
            )
            .len(),
            2
        );
    }
    let dirs = [
        "s_sweep_shard1-of-3",
        "s_sweep_shard2-of-3",
        "s_sweep_shard3-of-3",
    ];
    let mut args = vec!["sweep", "merge", "s.toml"];
    args.extend(dirs);
    args.extend(["--out", "all"]);
    let out = emsopt(&args, d.path());
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        text.contains("merged 6 of 6 points from 3 folders; 0 missing, 0 duplicate"),
        "{text}"
    );
    let csv = std::fs::read_to_string(d.path().join("all/results.csv")).unwrap();
    let idx: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(
        idx,
        ["0", "0", "1", "1", "2", "2", "3", "3", "4", "4", "5", "5"]
    );
    assert_eq!(parquet_equals_csv(&d.path().join("all")), 12);
    for dir in dirs {
        assert_eq!(parquet_equals_csv(&d.path().join(dir)), 4);
    }
    // The non-numeric axis gets a bar chart, the numeric one a line plot.
    assert!(d.path().join("all/saving_vs_cycle_source.svg").exists());
    assert!(d
        .path()
        .join("all/saving_vs_battery_capacity_ah.png")
        .exists());
    let out = emsopt(
        &[
            "sweep", "merge", "s.toml", dirs[0], dirs[0], "--out", "part",
        ],
        d.path(),
    );
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        text.contains("merged 2 of 6 points from 2 folders; 4 missing, 2 duplicate"),
        "{text}"
    );
    // An incomplete merge is a failure a batch pipeline can see, and its tables hold the
    // points found.
    assert!(!out.status.success());
    assert_eq!(parquet_equals_csv(&d.path().join("part")), 4);
    must_contain(
        &String::from_utf8_lossy(&out.stderr),
        &["incomplete", "4 missing", "2 duplicate"],
    );
    assert!(
        text.contains("missing: battery.capacity_ah=40;cycle.source=artemis_rural_road"),
        "{text}"
    );
    let e = fails(&["sweep", "s.toml", "--shard", "4/3"], d.path());
    must_contain(&e, &["4/3", "1 ≤ K ≤ N"]);
    write(
        d.path(),
        "bad.toml",
        "[axes]\n\"battery.capacity_ah\" = [40, -5]\n",
    );
    let e = fails(&["sweep", "bad.toml"], d.path());
    must_contain(&e, &["bad.toml", "battery.capacity_ah=-5"]);
}

#[test]
fn a_sweep_folder_is_bound_to_what_produced_it() {
    let d = tempfile::tempdir().unwrap();
    let sweep = "base = \"base.toml\"\nstrategies = [\"BL1\", \"RT1\"]\n[axes]\n\"battery.capacity_ah\" = [50, 70]\n";
    write(d.path(), "base.toml", "[loads.aux]\npower_w = 750.0\n");
    write(d.path(), "s.toml", sweep);
    succeeds(&["sweep", "s.toml"], d.path());
    let dir = d.path().join("s_sweep");
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(manifest["points"], 2);
    let first = std::fs::read_to_string(dir.join("results.jsonl")).unwrap();
    // Rerun unchanged: nothing to do, and the records are rewritten losslessly (sorted,
    // every float round-trips), byte for byte.
    let again = succeeds(&["sweep", "s.toml"], d.path());
    must_contain(&again, &["ran 0", "skipped 2 already done"]);
    assert_eq!(
        std::fs::read_to_string(dir.join("results.jsonl")).unwrap(),
        first
    );
    let csv = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    succeeds(
        &["sweep", "merge", "s.toml", "s_sweep", "--out", "m"],
        d.path(),
    );
    assert_eq!(
        std::fs::read_to_string(d.path().join("m/results.jsonl")).unwrap(),
        first
    );
    assert_eq!(
        std::fs::read_to_string(d.path().join("m/results.csv")).unwrap(),
        csv
    );
    // Edit the base scenario: the old records are not the new sweep's; refused, not reused.
    write(d.path(), "base.toml", "[loads.aux]\npower_w = 900.0\n");
    let e = fails(&["sweep", "s.toml"], d.path());
    must_contain(&e, &["s_sweep", "another sweep", "--fresh"]);
    assert_eq!(
        std::fs::read_to_string(dir.join("results.jsonl")).unwrap(),
        first
    );
    // Shards of the old sweep do not merge into the new one.
    let e = fails(
        &["sweep", "merge", "s.toml", "s_sweep", "--out", "m2"],
        d.path(),
    );
    must_contain(&e, &["s_sweep", "another sweep"]);
    // Another strategy list is another sweep too.
    write(d.path(), "base.toml", "[loads.aux]\npower_w = 750.0\n");
    write(d.path(), "s.toml", &sweep.replace("\"RT1\"", "\"OPTI1\""));
    fails(&["sweep", "s.toml"], d.path());
    // --fresh starts afresh: every point runs again, none of the old records remain.
    write(d.path(), "s.toml", sweep);
    write(d.path(), "base.toml", "[loads.aux]\npower_w = 900.0\n");
    let out = succeeds(&["sweep", "s.toml", "--fresh"], d.path());
    must_contain(&out, &["ran 2", "skipped 0"]);
    let fresh = std::fs::read_to_string(dir.join("results.jsonl")).unwrap();
    assert_eq!(fresh.lines().count(), 2);
    assert_ne!(fresh, first);
    // A folder with results but no manifest is refused too.
    std::fs::remove_file(dir.join("sweep.json")).unwrap();
    let e = fails(&["sweep", "s.toml"], d.path());
    must_contain(&e, &["sweep.json", "--fresh"]);
}

#[test]
fn a_grown_sweep_runs_only_its_new_points_and_equals_a_fresh_run() {
    let d = tempfile::tempdir().unwrap();
    write(d.path(), "base.toml", "[loads.aux]\npower_w = 750.0\n");
    let head = "base = \"base.toml\"\nstrategies = [\"BL1\", \"RT1\"]\n[axes]\n";
    write(
        d.path(),
        "s.toml",
        &format!("{head}\"battery.capacity_ah\" = [50, 70]\n"),
    );
    must_contain(&succeeds(&["sweep", "s.toml"], d.path()), &["ran 2"]);
    let dir = d.path().join("s_sweep");
    let read = |p: &Path| std::fs::read_to_string(p).unwrap();
    // Grown: a value between the two and a new axis, at the base's own value and another.
    // The two finished points are the scenarios of (50, 750 W) and (70, 750 W): kept and
    // renumbered, not rerun.
    let grown = format!(
        "{head}\"battery.capacity_ah\" = [50, 60, 70]\n\"loads.aux.power_w\" = [750.0, 900.0]\n"
    );
    write(d.path(), "s.toml", &grown);
    let out = succeeds(&["sweep", "s.toml"], d.path());
    must_contain(
        &out,
        &["kept 2 finished points", "ran 4 (0 failed), skipped 2"],
    );
    assert!(!dir.join("results_dropped.jsonl").exists());
    // The same sweep fresh in another folder: the same records and table, byte for byte.
    must_contain(
        &succeeds(&["sweep", "s.toml", "--out", "fresh"], d.path()),
        &["ran 6"],
    );
    // The same sweep fresh in another folder: the same records and table, but for the
    // solve times (wall clock).
    let fresh = d.path().join("fresh");
    let untimed_jsonl = |p: &Path| -> Vec<serde_json::Value> {
        read(p)
            .lines()
            .map(|l| {
                let mut r: serde_json::Value = serde_json::from_str(l).unwrap();
                for s in r["strategies"].as_array_mut().unwrap() {
                    s.as_object_mut().unwrap().remove("solve_time_ms").unwrap();
                }
                r
            })
            .collect()
    };
    let untimed_csv = |p: &Path| -> Vec<Vec<String>> {
        let text = read(p);
        let at = text
            .lines()
            .next()
            .unwrap()
            .split(',')
            .position(|h| h == "solve_time_ms")
            .unwrap();
        text.lines()
            .map(|l| {
                let mut cells: Vec<String> = l.split(',').map(str::to_string).collect();
                cells.remove(at);
                cells
            })
            .collect()
    };
    let records = untimed_jsonl(&dir.join("results.jsonl"));
    assert_eq!(records.len(), 6);
    assert_eq!(records, untimed_jsonl(&fresh.join("results.jsonl")));
    assert_eq!(
        untimed_csv(&dir.join("results.csv")),
        untimed_csv(&fresh.join("results.csv"))
    );
    // The grown folder merges as any sweep's shard.
    succeeds(
        &["sweep", "merge", "s.toml", "s_sweep", "--out", "m"],
        d.path(),
    );
    assert_eq!(
        untimed_csv(&d.path().join("m/results.csv")),
        untimed_csv(&dir.join("results.csv"))
    );
    // Shrunk: the 70 Ah points are no longer asked for; their records are moved aside, not
    // lost, and nothing runs.
    write(
        d.path(),
        "s.toml",
        &grown.replace("[50, 60, 70]", "[50, 60]"),
    );
    let out = succeeds(&["sweep", "s.toml"], d.path());
    must_contain(
        &out,
        &["kept 4", "moved 2", "results_dropped.jsonl", "ran 0"],
    );
    let dropped = read(&dir.join("results_dropped.jsonl"));
    assert_eq!(dropped.lines().count(), 2);
    assert!(
        dropped
            .lines()
            .all(|l| l.contains("battery.capacity_ah=70")),
        "{dropped}"
    );
    // A data file that only a point names: the points on it run again when it changes, the
    // others are kept.
    let urban = read(&Path::new(env!("CARGO_MANIFEST_DIR")).join("data/cycles/artemis_urban.csv"));
    let cut = |n: usize| urban.lines().take(n).collect::<Vec<_>>().join("\n") + "\n";
    write(d.path(), "c.csv", &cut(200));
    let on_file = format!(
        "{head}\"battery.capacity_ah\" = [50]\n\"cycle.source\" = [\"artemis_rural_road\", \"c.csv\"]\n"
    );
    write(d.path(), "s.toml", &on_file);
    must_contain(
        &succeeds(&["sweep", "s.toml"], d.path()),
        &["kept 1", "moved 3", "ran 1 (0 failed), skipped 1"],
    );
    write(d.path(), "c.csv", &cut(150));
    must_contain(
        &succeeds(&["sweep", "s.toml"], d.path()),
        &["kept 1", "moved 1", "ran 1 (0 failed), skipped 1"],
    );
    assert_eq!(read(&dir.join("results_dropped.jsonl")).lines().count(), 6);
    // --fresh on a folder that would grow starts it over: every point runs, nothing is kept
    // (the same sweep again is no other sweep: --fresh then runs nothing).
    write(d.path(), "s.toml", &on_file.replace("[50]", "[50, 60]"));
    must_contain(
        &succeeds(&["sweep", "s.toml", "--fresh"], d.path()),
        &["ran 4 (0 failed), skipped 0"],
    );
    assert!(!dir.join("results_dropped.jsonl").exists());
    // Another base is still another sweep: refused.
    write(d.path(), "base.toml", "[loads.aux]\npower_w = 800.0\n");
    must_contain(
        &fails(&["sweep", "s.toml"], d.path()),
        &["another sweep", "--fresh"],
    );
    // A Sobol design grows by its count: its first points stay, so they are kept.
    let sobol = "strategies = [\"BL1\"]\n[design]\nsampler = \"sobol\"\ncount = 4\nseed = 7\n[design.ranges]\n\"battery.capacity_ah\" = [40.0, 100.0]\n";
    write(d.path(), "d.toml", sobol);
    must_contain(&succeeds(&["sweep", "d.toml"], d.path()), &["ran 4"]);
    write(d.path(), "d.toml", &sobol.replace("count = 4", "count = 8"));
    must_contain(
        &succeeds(&["sweep", "d.toml"], d.path()),
        &["kept 4 finished points", "ran 4 (0 failed), skipped 4"],
    );
}

#[test]
fn a_second_sweep_into_a_running_ones_folder_is_refused() {
    let d = tempfile::tempdir().unwrap();
    write(
        d.path(),
        "s.toml",
        "strategies = [\"BL1\"]\n[axes]\n\"battery.capacity_ah\" = [50]\n",
    );
    std::fs::create_dir(d.path().join("s_sweep")).unwrap();
    // Hold the lock as a running sweep does (an OS lock: released when its holder ends,
    // however it ends, so a crash cannot leave it stuck).
    let lock = std::fs::File::create(d.path().join("s_sweep/.sweep.lock")).unwrap();
    lock.lock().unwrap();
    let e = fails(&["sweep", "s.toml"], d.path());
    must_contain(&e, &["s_sweep", "another emsopt sweep is running"]);
    drop(lock);
    succeeds(&["sweep", "s.toml"], d.path());
}

#[test]
fn nonsense_and_oversized_settings_are_errors_naming_the_key() {
    let d = tempfile::tempdir().unwrap();
    write(
        d.path(),
        "bat10.csv",
        "soc,voc_V,r_dis_ohm,r_chg_ohm\n0,11.8,0.02,0.02\n10,12.8,0.01,0.01\n",
    );
    for (toml, parts) in [
        (
            "[strategies.grid]\npoints = 1000000000\n",
            &["strategies.grid.points = 1000000000", "10001"][..],
        ),
        ("[strategies.grid]\npoints = 1\n", &["strategies.grid.points = 1", "2..="][..]),
        (
            "[strategies.grid2]\nalt_points = 100000\n",
            &["strategies.grid2.alt_points = 100000", "256"][..],
        ),
        (
            "[strategies]\nrun = [\"DP1\"]\n[strategies.dp]\nsoc_points = 10000000\n",
            &["strategies.dp.soc_points", "GiB"][..],
        ),
        (
            "[strategies]\nrun = [\"DP1\"]\n[strategies.dp]\nsoc_points = 100000\ncontrol_points = 10001\n",
            &["strategies.dp.soc_points × control_points", "min"][..],
        ),
        (
            "[strategies]\nrun = [\"DP2\"]\n[strategies.dp2]\nalt_points = 400\ndc_points = 400\n",
            &["strategies.dp2", "stage evaluations"][..],
        ),
        (
            "[strategies.opti1]\nmax_evaluations = 100000\n",
            &["strategies.opti1.max_evaluations = 100000"][..],
        ),
        ("time_step_s = 5000\n", &["time_step_s = 5000", "0.000 km", "17.272 km"][..]),
        ("time_step_s = 0.0005\n", &["time_step_s", "2.162e6 samples", "1000000"][..]),
        (
            "vehicle_file = \"v.toml\"\n[vehicle]\nmass_kg = 1200.0\n",
            &["vehicle_file", "[vehicle]"][..],
        ),
        (
            "[battery]\nsource = \"bat10.csv\"\ntable_capacity_ah = 60\ncoulombic_efficiency = 0.9\n",
            &["bat10.csv", "soc", "10", "soc_pct"][..],
        ),
    ] {
        write(d.path(), "s.toml", toml);
        let e = fails(&["run", "s.toml"], d.path());
        must_contain(&e, parts);
        // Named by the file that holds the bad value (the scenario, or the data file).
        if parts[0] != "bat10.csv" {
            must_contain(&e, &["s.toml"]);
        }
    }
    write(
        d.path(),
        "fast.csv",
        "time_s,speed_kmh\n0,0\n1,1e308\n2,0\n",
    );
    let e = fails(&["energy", "--cycle", "fast.csv"], d.path());
    must_contain(&e, &["fast.csv", "km/h", "unit"]);
}

#[test]
fn the_fmu_packs_only_an_fmu_library() {
    let d = tempfile::tempdir().unwrap();
    write(
        d.path(),
        "not_a_library.so",
        "root:x:0:0:root:/root:/bin/bash\n",
    );
    let out = Command::new(env!("CARGO_BIN_EXE_emsopt"))
        .args(["fmu", "build", "--case", "1", "--out", "x.fmu"])
        .env("EMSOPT_FMU_LIBRARY", d.path().join("not_a_library.so"))
        .current_dir(d.path())
        .output()
        .unwrap();
    assert!(!out.status.success());
    must_contain(
        &String::from_utf8_lossy(&out.stderr),
        &["not_a_library.so", "not an FMU library", "not an ELF file"],
    );
    // An ELF that is no shared object (this program itself) is refused too.
    let out = Command::new(env!("CARGO_BIN_EXE_emsopt"))
        .args(["fmu", "build", "--case", "1", "--out", "x.fmu"])
        .env("EMSOPT_FMU_LIBRARY", env!("CARGO_BIN_EXE_emsopt"))
        .current_dir(d.path())
        .output()
        .unwrap();
    assert!(!out.status.success());
    must_contain(
        &String::from_utf8_lossy(&out.stderr),
        &["not an FMU library"],
    );
    assert!(!d.path().join("x.fmu").exists());
}

#[test]
fn every_path_the_docs_name_exists() {
    // A path in backticks that starts at the repository's root must be there: the map of
    // the code stays true as files move.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let roots = [
        "crates/",
        "src/",
        "tests/",
        "docs/",
        "data/",
        "scenarios/",
        "sweeps/",
        ".ci/",
        "deploy/",
        "examples/",
        "benches/",
        "tools/",
    ];
    let mut checked = 0;
    for doc in ["ARCHITECTURE.md", "README.md", "docs/model.md"] {
        let text = std::fs::read_to_string(root.join(doc)).unwrap();
        for (i, part) in text.split('`').enumerate() {
            let candidate = part.split_whitespace().next().unwrap_or("");
            if i % 2 == 1
                && roots.iter().any(|r| candidate.starts_with(r))
                && !candidate.contains('*')
            {
                checked += 1;
                assert!(
                    root.join(candidate).exists(),
                    "{doc} names `{candidate}`, which does not exist"
                );
            }
        }
    }
    assert!(checked > 20, "{checked} paths checked");
}

#[test]
fn the_readme_slurm_job_is_the_job_file() {
    // One source: the README shows deploy/slurm/sweep.sbatch as it is, the file
    // .ci/slurm-sweep submits to a real Slurm.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let job = std::fs::read_to_string(root.join("deploy/slurm/sweep.sbatch")).unwrap();
    assert!(
        readme.contains(&format!("```sh\n{job}```")),
        "README's Slurm job differs from deploy/slurm/sweep.sbatch: paste the file"
    );
    assert!(job.contains("--shard auto") && job.contains("#SBATCH --array=1-"));
}

#[test]
fn a_points_csv_is_the_explicit_list_it_writes() {
    let d = tempfile::tempdir().unwrap();
    // The same three points as a TOML list and as a CSV (an empty cell: the base's value).
    write(
        d.path(),
        "list.toml",
        "strategies = [\"BL1\"]\npoints = [{ \"battery.capacity_ah\" = 40, \"loads.aux.power_w\" = 600.5 }, { \"battery.capacity_ah\" = 70 }, { \"battery.capacity_ah\" = 100, \"loads.aux.power_w\" = 900.0 }]\n",
    );
    write(
        d.path(),
        "design.csv",
        "battery.capacity_ah,loads.aux.power_w\n40,600.5\n70,\n100,900.0\n",
    );
    write(
        d.path(),
        "csv.toml",
        "strategies = [\"BL1\"]\npoints_csv = \"design.csv\"\n",
    );
    succeeds(&["sweep", "list.toml"], d.path());
    must_contain(&succeeds(&["sweep", "csv.toml"], d.path()), &["ran 3"]);
    let read = |f: &str| std::fs::read_to_string(d.path().join(f)).unwrap();
    let keys = |f: &str| -> Vec<String> {
        read(f)
            .lines()
            .map(|l| {
                serde_json::from_str::<serde_json::Value>(l).unwrap()["point"]
                    .as_str()
                    .unwrap()
                    .to_string()
            })
            .collect()
    };
    assert_eq!(
        keys("list_sweep/results.jsonl"),
        keys("csv_sweep/results.jsonl")
    );
    assert_eq!(keys("csv_sweep/results.jsonl")[1], "battery.capacity_ah=70");
    // Bad files are named with the line and the fix.
    for (text, words) in [
        (
            "battery.capacity_ah,battery.capacity_ah\n40,50\n",
            &["design.csv:1", "twice"][..],
        ),
        ("battery.capacity_ah\n40\n40\n", &["the same", "once"][..]),
        (
            "battery.capacity_ah,loads.aux.power_w\n40,600\n50\n",
            &["design.csv:3", "one cell per key"][..],
        ),
        ("battery.capacity_ah\n", &["no points"][..]),
        (
            "battery.capacity_ah,loads.aux.power_w\n40,600\n,\n",
            &["design.csv:3", "every cell is empty"][..],
        ),
        ("battery.no_such_key\n40\n", &["no_such_key"][..]),
        ("battery.capacity_ah\nlots\n", &["lots"][..]),
    ] {
        write(d.path(), "design.csv", text);
        must_contain(&fails(&["sweep", "csv.toml", "--plan"], d.path()), words);
    }
    write(
        d.path(),
        "both.toml",
        "points_csv = \"design.csv\"\n[axes]\n\"battery.capacity_ah\" = [40]\n",
    );
    must_contain(&fails(&["sweep", "both.toml"], d.path()), &["give one"]);
}

#[test]
fn a_sweep_plan_sizes_the_tasks_from_the_measured_peaks() {
    let d = tempfile::tempdir().unwrap();
    write(
        d.path(),
        "s.toml",
        "strategies = [\"BL1\", \"RT1\"]\n[axes]\n\"battery.capacity_ah\" = [40, 70, 100]\n",
    );
    let plan: serde_json::Value =
        serde_json::from_str(&succeeds(&["sweep", "s.toml", "--plan"], d.path())).unwrap();
    assert_eq!(plan["points"], 3);
    assert_eq!(plan["strategies"], serde_json::json!(["BL1", "RT1"]));
    assert_eq!(plan["longest_cycle_s"], 1081.0);
    assert_eq!(plan["task_memory_mb"], 64);
    assert_eq!(plan["merge_memory_mb"], 128);
    assert!(!d.path().join("s_sweep").exists(), "--plan runs nothing");
    write(
        d.path(),
        "s.toml",
        "strategies = [\"BL1\", \"DP1\"]\n[axes]\n\"battery.capacity_ah\" = [40, 70, 100]\n",
    );
    let plan: serde_json::Value =
        serde_json::from_str(&succeeds(&["sweep", "s.toml", "--plan"], d.path())).unwrap();
    assert_eq!(plan["task_memory_mb"], 160);
    fails(&["sweep", "s.toml", "--plan", "--out", "x"], d.path());
    // The job files use it: the array's memory from --plan, the merge after the array.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let submit = std::fs::read_to_string(root.join("deploy/slurm/submit.sh")).unwrap();
    must_contain(&submit, &["--plan", "--mem=", "--dependency=\"afterok:"]);
}

#[test]
fn shard_auto_takes_the_shard_from_the_scheduler_and_refuses_without_one() {
    let d = tempfile::tempdir().unwrap();
    write(
        d.path(),
        "s.toml",
        "strategies = [\"BL1\"]\n[axes]\n\"battery.capacity_ah\" = [40, 50, 60, 70, 80]\n",
    );
    let run = |env: &[(&str, &str)], shard: &str| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_emsopt"));
        c.args(["-q", "sweep", "s.toml", "--shard", shard])
            .current_dir(d.path());
        for v in ["SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX"] {
            c.env_remove(v);
        }
        c.envs(env.iter().copied()).output().unwrap()
    };
    let out = run(&[], "auto");
    assert!(!out.status.success());
    must_contain(
        &String::from_utf8_lossy(&out.stderr),
        &[
            "--shard auto",
            "SLURM_ARRAY_TASK_ID",
            "JOB_COMPLETION_INDEX",
            "--shard K/N",
        ],
    );
    let slurm = [
        ("SLURM_ARRAY_TASK_ID", "4"),
        ("SLURM_ARRAY_TASK_MIN", "3"),
        ("SLURM_ARRAY_TASK_MAX", "4"),
        ("SLURM_ARRAY_TASK_COUNT", "2"),
    ];
    let out = run(&slurm, "auto");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("shard 2 of 2"));
    // Shard 2 of 2: the points with odd index, 50 and 70.
    let keys = jsonl_keys(&d.path().join("s_sweep_shard2-of-2/results.jsonl"));
    assert_eq!(keys.len(), 2, "{keys:?}");
    let out = run(&[("JOB_COMPLETION_INDEX", "0")], "auto/5");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        jsonl_keys(&d.path().join("s_sweep_shard1-of-5/results.jsonl")).len(),
        1
    );
}

#[test]
fn the_summary_records_the_version_and_the_commit() {
    let d = tempfile::tempdir().unwrap();
    write(d.path(), "s.toml", "[strategies]\nrun = [\"BL1\"]\n");
    let out = succeeds(&["run", "s.toml", "--json"], d.path());
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(j["emsopt_version"], env!("CARGO_PKG_VERSION"));
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let head = Command::new("git")
        .args(["rev-parse", "HEAD"])
        .current_dir(root)
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string());
    match head {
        // Built in the repository: the commit checked out when emsopt-io was built.
        Some(h) => {
            let c = j["emsopt_commit"].as_str().expect("a commit");
            assert!(
                c.len() == 40 && c.chars().all(|x| x.is_ascii_hexdigit()),
                "{c}"
            );
            assert_eq!(c, h, "built from another commit than HEAD: rebuild");
        }
        None => assert!(j["emsopt_commit"].is_null()),
    }
}

/// A run in which every strategy fails writes nothing: the folder keeps an earlier good
/// run's files, byte for byte, and the message says so. A run that fails before writing
/// (a bad scenario, a zoom window outside the cycle) leaves no folder it created.
#[test]
fn a_run_that_produces_nothing_keeps_the_earlier_run_and_creates_no_folder() {
    let d = tempfile::tempdir().unwrap();
    write(
        d.path(),
        "good.toml",
        "[strategies]\nrun = [\"BL1\", \"RT1\"]\n",
    );
    write(
        d.path(),
        "bad.toml",
        "[battery]\ncurrent_max_a = 40\n[strategies]\nrun = [\"BL1\", \"RT1\"]\n",
    );
    succeeds(
        &["run", "good.toml", "--out", "res", "--no-report"],
        d.path(),
    );
    let snapshot = |dir: &Path| -> Vec<(String, Vec<u8>)> {
        let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
            .unwrap()
            .flatten()
            .map(|e| {
                (
                    e.file_name().to_string_lossy().into_owned(),
                    std::fs::read(e.path()).unwrap(),
                )
            })
            .collect();
        v.sort();
        v
    };
    let before = snapshot(&d.path().join("res"));
    assert!(before.iter().any(|(n, _)| n == "timeseries_RT1.csv"));
    let e = fails(&["run", "bad.toml", "--out", "res"], d.path());
    must_contain(
        &e,
        &[
            "every strategy failed (BL1, RT1)",
            "Nothing was written",
            "res keeps what it held",
        ],
    );
    assert_eq!(snapshot(&d.path().join("res")), before);
    let e = fails(&["run", "missing.toml", "--out", "new/deeper"], d.path());
    must_contain(&e, &["missing.toml"]);
    assert!(!d.path().join("new").exists());
    let e = fails(
        &["run", "good.toml", "--out", "zoomed", "--zoom", "5000:6000"],
        d.path(),
    );
    must_contain(
        &e,
        &[
            "zoom window 5000:6000 s lies outside the cycle",
            "0..1081 s",
        ],
    );
    assert!(!d.path().join("zoomed").exists());
}

#[test]
fn version_names_the_commit() {
    let d = tempfile::tempdir().unwrap();
    let out = succeeds(&["--version"], d.path());
    assert!(out.starts_with("emsopt 0.1.0 (commit "), "{out}");
}

/// The README's example scenario is one emsopt reads and builds (`emsopt scenario show`).
#[test]
fn the_readmes_example_scenario_builds() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let section = &readme[readme.find("## The scenario file").unwrap()..];
    let start = section.find("```toml\n").unwrap() + "```toml\n".len();
    let body = &section[start..start + section[start..].find("```").unwrap()];
    let d = tempfile::tempdir().unwrap();
    write(d.path(), "example.toml", body);
    let shown = succeeds(&["scenario", "show", "example.toml"], d.path());
    must_contain(
        &shown,
        &[
            "regulator_max_v = 14.5",
            "[battery.polarisation]\nenabled = true",
        ],
    );
}

/// A cycle exported by a European spreadsheet (semicolons, decimal commas) gives what the
/// same cycle comma-separated gives.
#[test]
fn a_semicolon_cycle_with_decimal_commas_reads_as_the_plain_one() {
    let d = tempfile::tempdir().unwrap();
    write(
        d.path(),
        "plain.csv",
        "time_s,speed_kmh\n0,0\n1,5.5\n2,10.25\n3,10.25\n4,0\n",
    );
    write(
        d.path(),
        "excel.csv",
        "time_s;speed_kmh\n0;0\n1;5,5\n2;10,25\n3;10,25\n4;0\n",
    );
    let plain = succeeds(&["energy", "--cycle", "plain.csv", "--json"], d.path());
    let excel = succeeds(&["energy", "--cycle", "excel.csv", "--json"], d.path());
    let j = |s: &str| -> serde_json::Value { serde_json::from_str(s).unwrap() };
    let (mut a, mut b) = (j(&plain), j(&excel));
    // The cycles' names are their files'.
    a["cycle"] = serde_json::Value::Null;
    b["cycle"] = serde_json::Value::Null;
    assert_eq!(a, b);
}

/// A shard checks the values of its own points only: a bad value stops the shard that
/// would run it, before it runs anything, and not the others.
#[test]
fn a_shard_checks_only_its_own_values() {
    let d = tempfile::tempdir().unwrap();
    write(
        d.path(),
        "sw.toml",
        "strategies = [\"BL1\"]\n[axes]\n\"battery.capacity_ah\" = [40, -1]\n",
    );
    succeeds(
        &["sweep", "sw.toml", "--shard", "1/2", "--out", "one"],
        d.path(),
    );
    let e = fails(
        &["sweep", "sw.toml", "--shard", "2/2", "--out", "two"],
        d.path(),
    );
    must_contain(&e, &["axis value battery.capacity_ah=-1"]);
    let results = d.path().join("two").join("results.jsonl");
    assert!(
        !results.exists() || std::fs::read_to_string(&results).unwrap().is_empty(),
        "nothing ran"
    );
}

/// A time-based VECTO driving cycle (`<t>, <v>, <grad>`, `.vdri` or `.csv`) reads as the same
/// cycle in emsopt's columns.
#[test]
fn a_vecto_cycle_reads_as_the_plain_one() {
    let d = tempfile::tempdir().unwrap();
    write(
        d.path(),
        "plain.csv",
        "time_s,speed_kmh,grade_pct\n0,0,0\n1,5.5,1.5\n2,10.25,2\n3,10.25,-1\n4,0,0\n",
    );
    write(
        d.path(),
        "cycle.vdri",
        "# a VECTO cycle\n<t>,<v>,<grad>,<Padd>\n0,0,0,0\n1,5.5,1.5,0\n2,10.25,2,0\n3,10.25,-1,0\n4,0,0,0\n",
    );
    let j = |s: &str| -> serde_json::Value {
        let mut v: serde_json::Value = serde_json::from_str(s).unwrap();
        v["cycle"] = serde_json::Value::Null;
        v["notes"] = serde_json::Value::Null;
        v
    };
    let plain = succeeds(&["energy", "--cycle", "plain.csv", "--json"], d.path());
    let vecto = succeeds(&["energy", "--cycle", "cycle.vdri", "--json"], d.path());
    assert_eq!(j(&plain), j(&vecto));
}

/// A distance-based VECTO cycle (`<s>, <v>, <stop>, <grad>`, in VECTO's published layout
/// with a comment and an extra column) is driven into time by the documented driver: the
/// distance is the rows', the time the analytic one at 1 m/s² both ways, and it runs a
/// scenario; a stop without a dwell and a driver out of range are refused by name.
#[test]
fn a_distance_based_vecto_cycle_is_driven_into_time() {
    let d = tempfile::tempdir().unwrap();
    write(
        d.path(),
        "dist.vdri",
        "# a distance-based VECTO cycle\n<s>,<v>,<stop>,<grad>,<Padd>\n0,0,3,0,0\n1,50,0,1.0,0\n500,0,5,0,0\n501,30,0,-0.5,0\n900,0,0,0,0\n",
    );
    let e: serde_json::Value = serde_json::from_str(&succeeds(
        &["energy", "--cycle", "dist.vdri", "--json"],
        d.path(),
    ))
    .unwrap();
    let km = e["distance_km"].as_f64().unwrap();
    assert!((km - 0.9).abs() < 1e-6, "{km} km");
    // 3 s standing; 50 km/h reached and left at 1 m/s² (2 × 13.89 s over 2 × 96.45 m) with
    // 307.1 m between at 13.89 m/s; 5 s standing; 30 km/h likewise (2 × 8.33 s, 330.6 m):
    // 114.2 s in all.
    let t = e["duration_s"].as_f64().unwrap();
    assert!((t - 114.2).abs() < 0.2, "{t} s");
    write(
        d.path(),
        "s.toml",
        "[cycle]\nsource = \"dist.vdri\"\ndriver_accel_mps2 = 1.5\n[strategies]\nrun = [\"BL1\"]\n",
    );
    let out = succeeds(&["run", "s.toml", "--json", "--no-report"], d.path());
    assert!(
        out.contains("distance-based VECTO cycle driven into time"),
        "{out}"
    );
    write(
        d.path(),
        "bad.vdri",
        "<s>,<v>,<stop>\n0,0,2\n10,0,0\n20,20,0\n",
    );
    let e = fails(&["energy", "--cycle", "bad.vdri"], d.path());
    must_contain(&e, &["bad.vdri", "row 1", "stop time"]);
    write(
        d.path(),
        "d.toml",
        "[cycle]\nsource = \"dist.vdri\"\ndriver_decel_mps2 = 0.0\n",
    );
    let e = fails(&["run", "d.toml"], d.path());
    must_contain(&e, &["cycle.driver_decel_mps2 = 0", "(0, 10]"]);
}

/// The misleading cases of the hostile-input review, each named by the user's key and value
/// before anything runs.
#[test]
fn user_values_are_named_by_their_key_before_any_solve() {
    let d = tempfile::tempdir().unwrap();
    for (text, parts) in [
        (
            "[battery]\ncapacity_ah = 1e308\n",
            &["s.toml", "'battery.capacity_ah' = 1e308", "too large"][..],
        ),
        (
            "[strategies.opti1]\ninitial_bracket = [4.0, 2.0]\n",
            &[
                "strategies.opti1.initial_bracket = [4, 2]",
                "the lower first",
            ][..],
        ),
        (
            "[strategies.opti1]\ntolerance_soc_pct = 0\n",
            &["strategies.opti1.tolerance_soc_pct = 0", "> 0"][..],
        ),
        ("[strategies]\nrun = []\n", &["strategies.run = []"][..]),
        (
            "[strategies]\nrun = [\"BL1\", \"bl1\"]\n",
            &["strategies.run names BL1 twice"][..],
        ),
    ] {
        write(d.path(), "s.toml", text);
        let e = fails(&["run", "s.toml"], d.path());
        must_contain(&e, parts);
        assert!(!e.contains("inf"), "{e}");
    }
    write(d.path(), "car.json", "{\"mass_kg\": 1200}\n");
    let e = fails(
        &["energy", "--cycle", "nedc", "--vehicle", "car.json"],
        d.path(),
    );
    must_contain(&e, &["car.json", "'.json' is neither", ".toml", ".yaml"]);
}

#[test]
fn a_sampled_design_runs_as_its_points_list_and_is_reproducible() {
    let d = tempfile::tempdir().unwrap();
    let design = |sampler: &str, seed: u64| {
        format!(
            "strategies = [\"BL1\", \"RT1\"]\n[design]\nsampler = \"{sampler}\"\ncount = 8\nseed = {seed}\n[design.ranges]\n\"battery.capacity_ah\" = [40.0, 100.0]\n\"alternator.claw_pole.rated_current_a\" = [110, 150]\n"
        )
    };
    for sampler in ["latin_hypercube", "sobol"] {
        write(d.path(), "a.toml", &design(sampler, 3));
        write(d.path(), "b.toml", &design(sampler, 3));
        write(d.path(), "c.toml", &design(sampler, 4));
        let keys = |name: &str| {
            let out = format!("{sampler}_{name}_out");
            succeeds(&["sweep", name, "--out", &out], d.path());
            // Points finish in any order: the set is what a seed fixes.
            let mut k = jsonl_keys(&d.path().join(format!("{out}/results.jsonl")));
            k.sort();
            k
        };
        let (a, b, c) = (keys("a.toml"), keys("b.toml"), keys("c.toml"));
        assert_eq!(a.len(), 8, "{sampler}: {a:?}");
        assert_eq!(
            a, b,
            "{sampler}: the same seed gives the same points, to the bit"
        );
        assert_ne!(a, c, "{sampler}: another seed, other points");
        // Every point inside its ranges, each key's 8 values in 8 different eighths.
        let mut eighths = std::collections::HashSet::new();
        for k in &a {
            let cap: f64 = k
                .split(';')
                .find_map(|kv| kv.strip_prefix("battery.capacity_ah="))
                .unwrap()
                .parse()
                .unwrap();
            assert!((40.0..100.0).contains(&cap), "{k}");
            eighths.insert(((cap - 40.0) / 60.0 * 8.0) as usize);
        }
        assert_eq!(eighths.len(), 8, "{sampler}: {a:?}");
        // A rerun resumes: nothing left to run.
        let out = emsopt(
            &["sweep", "a.toml", "--out", &format!("{sampler}_a.toml_out")],
            d.path(),
        );
        assert!(out.status.success());
        must_contain(
            &String::from_utf8_lossy(&out.stdout),
            &["ran 0", "skipped 8 already done"],
        );
    }
    write(
        d.path(),
        "bad.toml",
        "[design]\nsampler = \"sobol\"\ncount = 4\nseed = 1\n[design.ranges]\n\"battery.capacity_ah\" = [100.0, 40.0]\n",
    );
    must_contain(
        &fails(&["sweep", "bad.toml"], d.path()),
        &[
            "bad.toml",
            "design.ranges.\"battery.capacity_ah\"",
            "low < high",
        ],
    );
    write(
        d.path(),
        "both.toml",
        "[axes]\n\"battery.capacity_ah\" = [40]\n[design]\nsampler = \"sobol\"\ncount = 4\nseed = 1\n[design.ranges]\n\"battery.capacity_ah\" = [40.0, 100.0]\n",
    );
    must_contain(
        &fails(&["sweep", "both.toml"], d.path()),
        &["[design] with [axes]"],
    );
}

/// Every example of the README's "Cycle files" (a block after `<!-- cycle file: NAME -->`)
/// reads through `emsopt energy`, which gives the duration and distance the README states
/// after it (`` `emsopt energy --cycle NAME`: D s, X km``).
#[test]
fn the_readmes_data_files_run() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let start = readme
        .find("## Data files")
        .expect("README has a Data files section");
    let section = &readme[start..];
    let section = &section[..section[3..].find("\n## ").map_or(section.len(), |e| e + 3)];
    let d = tempfile::tempdir().unwrap();
    let marker = "<!-- data file: ";
    let mut seen = Vec::new();
    let mut rest = section;
    while let Some(at) = rest.find(marker) {
        rest = &rest[at + marker.len()..];
        let name = &rest[..rest.find(" -->").unwrap()];
        let open = rest.find("```").unwrap();
        let open = open + rest[open..].find('\n').unwrap() + 1;
        let body = &rest[open..open + rest[open..].find("```").unwrap()];
        rest = &rest[open + body.len() + 3..];
        write(d.path(), name, body);
        seen.push(name.to_string());
    }
    assert_eq!(seen.len(), 8, "{seen:?}");
    succeeds(
        &["run", "my_data.toml", "--out", "o", "--no-report"],
        d.path(),
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.path().join("o/summary.json")).unwrap())
            .unwrap();
    let provenance = summary["provenance"].to_string();
    // Every file is the model's, not the bundled data's.
    for f in [
        "short.csv (user file)",
        "engine_map.csv with engine_limits.csv (user files)",
        "alt_eta.csv and alt_imax.csv (user files)",
        "battery.csv (user file)",
        "aux.csv (user file",
    ] {
        assert!(provenance.contains(f), "{f} missing from {provenance}");
    }
    assert_eq!(summary["strategies"].as_array().unwrap().len(), 2);
    // A file broken as the section warns is refused with its name.
    write(
        d.path(),
        "alt_eta.csv",
        &std::fs::read_to_string(d.path().join("alt_eta.csv"))
            .unwrap()
            .replace(",10,0.", ",0,0."),
    );
    must_contain(
        &fails(&["run", "my_data.toml", "--out", "o2"], d.path()),
        &["alt_eta.csv", "above 0 A"],
    );
}

#[test]
fn the_readmes_cycle_files_read() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let start = readme
        .find("## Cycle files")
        .expect("README has a Cycle files section");
    let section = &readme[start..];
    let section = &section[..section[3..].find("\n## ").map_or(section.len(), |e| e + 3)];
    let d = tempfile::tempdir().unwrap();
    let marker = "<!-- cycle file: ";
    let mut seen = Vec::new();
    let mut rest = section;
    while let Some(at) = rest.find(marker) {
        rest = &rest[at + marker.len()..];
        let name = &rest[..rest.find(" -->").unwrap()];
        let open = rest.find("```csv\n").unwrap() + "```csv\n".len();
        let body = &rest[open..open + rest[open..].find("```").unwrap()];
        rest = &rest[open + body.len() + 3..];
        write(d.path(), name, body);
        let out = succeeds(&["energy", "--cycle", name, "--json"], d.path());
        let j: serde_json::Value = serde_json::from_str(&out).unwrap();
        let stated = format!(
            "`emsopt energy --cycle {name}`: {:.1} s, {:.3} km",
            j["duration_s"].as_f64().unwrap(),
            j["distance_km"].as_f64().unwrap()
        );
        let next = rest.trim_start().lines().next().unwrap_or("");
        assert!(
            next.starts_with(&stated),
            "README's figures for {name} differ from emsopt energy: {next:?}, want {stated:?}"
        );
        seen.push(name.to_string());
    }
    // One example per format the section describes.
    assert_eq!(
        seen,
        [
            "my_cycle.csv",
            "excel.csv",
            "fastsim.csv",
            "trip.vdri",
            "route.vdri",
            "log.csv"
        ]
    );
}

/// Completions name every subcommand; `manpage --dir` writes a page per command whole and
/// refuses a folder that is not there.
#[test]
fn completions_and_manual_pages_cover_every_command() {
    let d = tempfile::tempdir().unwrap();
    let bash = succeeds(&["completions", "bash"], d.path());
    must_contain(&bash, &["_emsopt()", "complete -F _emsopt"]);
    for sub in [
        "run", "energy", "scenario", "plot", "sweep", "fmu", "list", "manpage",
    ] {
        assert!(
            bash.contains(&format!("emsopt__subcmd__{sub}")),
            "{sub} missing from bash completions"
        );
    }
    for shell in ["zsh", "fish", "elvish", "powershell"] {
        assert!(
            !succeeds(&["completions", shell], d.path()).is_empty(),
            "{shell}"
        );
    }
    let top = succeeds(&["manpage"], d.path());
    must_contain(
        &top,
        &[".TH emsopt 1", ".SH SUBCOMMANDS", "emsopt\\-run(1)"],
    );
    std::fs::create_dir(d.path().join("man1")).unwrap();
    succeeds(&["manpage", "--dir", "man1"], d.path());
    let mut pages: Vec<String> = std::fs::read_dir(d.path().join("man1"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    pages.sort();
    assert!(pages.contains(&"emsopt-run.1".to_string()), "{pages:?}");
    assert!(
        pages.contains(&"emsopt-sweep-merge.1".to_string()),
        "{pages:?}"
    );
    assert!(
        pages.iter().all(|p| p.ends_with(".1")),
        "a temporary file left: {pages:?}"
    );
    let run = std::fs::read_to_string(d.path().join("man1/emsopt-run.1")).unwrap();
    must_contain(&run, &["\\-\\-with\\-dp", "\\-\\-out"]);
    let err = fails(&["manpage", "--dir", "absent"], d.path());
    must_contain(&err, &["absent", "not an existing folder"]);
}
