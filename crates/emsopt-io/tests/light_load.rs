//! One engine at light load (spec §1, third revision): with the zero-fuel torque from the
//! map's own Willans line, the marginal fuel per unit of extra work between the fuel cut and
//! the map is nowhere below the map's lightest-load slope; the closed-throttle correlation
//! (the earlier source, kept as an option) breaks that, which is what this test would catch.

use emsopt_core::engine::Engine;
use emsopt_io::scenario::Scenario;
use std::path::Path;

fn engine(extra: &str) -> Engine {
    let text = format!("[engine]\n{extra}\n");
    Scenario::parse("light_load.toml", &text)
        .unwrap()
        .build("light_load.toml", Path::new("."))
        .unwrap()
        .powertrain
        .engine
}

/// The map's lightest-load slope at speed `w`, kg/J: `∂ṁ/∂(T·ω)` between its two lowest
/// measured rows (15.6 and 31.2 N·m for SI95), bilinear as the map is.
fn map_slope(e: &Engine, w: f64) -> f64 {
    let t = e.fuel.y_axis().nodes();
    (e.fuel.eval(w, t[2]) - e.fuel.eval(w, t[1])) / ((t[2] - t[1]) * w)
}

/// The smallest ratio, over speeds every 25 rpm from 1000 to 6000 rpm and torques from the
/// fuel cut to the lowest measured row, of the marginal fuel (a centred difference of
/// 0.01 N·m) to the map's lightest-load slope at that speed, and the speed where it occurs.
fn worst_marginal(e: &Engine) -> (f64, f64) {
    let rpm = std::f64::consts::PI / 30.0;
    let t1 = e.fuel.y_axis().nodes()[1];
    let mut worst = (f64::INFINITY, 0.0);
    for k in 0..=200 {
        let w = (1000.0 + 25.0 * k as f64) * rpm;
        let t_cut = e.min_torque.eval(w);
        let slope = map_slope(e, w);
        for j in 1..100 {
            let t = t_cut + (t1 - t_cut) * j as f64 / 100.0;
            let h = 0.005;
            let m = (e.fuel_rate(w, t + h, true) - e.fuel_rate(w, t - h, true)) / (2.0 * h * w);
            if m / slope < worst.0 {
                worst = (m / slope, w / rpm);
            }
        }
    }
    worst
}

#[test]
fn the_marginal_fuel_is_nowhere_below_the_maps_lightest_slope() {
    let e = engine("");
    let (ratio, rpm) = worst_marginal(&e);
    // The cut torque is taken from the map's rows at 16 speeds per map interval, so the line
    // to zero fuel continues the map's first segment to within interpolation between them.
    assert!(
        ratio > 0.999,
        "marginal fuel at {ratio} of the map's slope at {rpm} rpm"
    );
    let w = 3000.0 * std::f64::consts::PI / 30.0;
    let t0 = e.min_torque.eval(w);
    assert!(
        (-30.0..-15.0).contains(&t0),
        "SI95's own zero-fuel torque at 3000 rpm: {t0} N·m"
    );
    assert_eq!(e.fuel_rate(w, t0, true), 0.0);
    assert!(e.fuel_rate(w, t0 + 0.1, true) > 0.0);
}

#[test]
fn the_closed_throttle_correlation_beats_the_map_and_the_open_throttle_does_not() {
    let table = engine("zero_fuel_torque = \"closed_throttle_table\"");
    let (ratio, _) = worst_marginal(&table);
    assert!(
        ratio < 0.8,
        "ADVISOR's correlation (−61 N·m at 3000 rpm) prices light-load work below the map: {ratio}"
    );
    let open = engine("overrun = \"throttle_open\"\nopen_throttle_drag_share = 0.6");
    let closed = engine("");
    let (ratio, _) = worst_marginal(&open);
    assert!(ratio > 0.995, "open throttle: {ratio}");
    let w = 2500.0 * std::f64::consts::PI / 30.0;
    let (t_open, t_closed) = (open.min_torque.eval(w), closed.min_torque.eval(w));
    assert!(
        (t_open - 0.6 * t_closed).abs() < 1e-12,
        "{t_open} vs {t_closed}"
    );
    // The idle fuel is the map's own zero-torque rate under either policy.
    assert_eq!(open.fuel_rate(w, 0.0, true), closed.fuel_rate(w, 0.0, true));
}

#[test]
fn a_drag_share_outside_its_range_names_the_key() {
    let sc = Scenario::parse(
        "light_load.toml",
        "[engine]\noverrun = \"throttle_open\"\nopen_throttle_drag_share = 1.5\n",
    )
    .unwrap();
    let e = sc
        .build("light_load.toml", Path::new("."))
        .unwrap_err()
        .to_string();
    assert!(e.contains("engine.open_throttle_drag_share = 1.5"), "{e}");
}
