//! The regulated 14 V net with a polarising battery (spec §2, third revision), the default
//! plant: the bus stays at or below the regulator's top at every instant of every step and at
//! or above its bottom while the alternator delivers short of a limit, the polarisation follows
//! its exact recursion, the energy books close with the branch's energy, BL1 at its set
//! point holds the bus there, and a constant-voltage charge decays as the battery polarises.
//! A branch of zero resistance is the unpolarised battery bit for bit.

use emsopt_core::strategy::Strategy;
use emsopt_io::output::timeseries_csv;
use emsopt_io::scenario::Scenario;
use emsopt_io::study::{self, Run};
use std::path::Path;

/// The default regulator window, V.
const TOP_V: f64 = 15.0;
const BOTTOM_V: f64 = 12.8;

/// The default plant: the regulated net with the polarising battery, BL1 and BL2 at 14.3 V.
fn regulated() -> Scenario {
    let sc = Scenario::default();
    assert_eq!(
        (sc.alternator.regulator_min_v, sc.alternator.regulator_max_v),
        (BOTTOM_V, TOP_V)
    );
    assert!(sc.battery.polarisation.enabled && sc.alternator.regulated);
    sc
}

/// Each step's bus flows and its polarisation at the step's end (V per branch), for either
/// case.
fn steps(run: &Run) -> Vec<(emsopt_core::flows::BusFlows, [f64; 2])> {
    match run {
        Run::Single(r) => r
            .history
            .iter()
            .flatten()
            .map(|h| (h.flows.bus, h.flows.u_p_next))
            .collect(),
        Run::Dual(r) => r
            .history
            .iter()
            .flatten()
            .map(|h| (h.flows.bus, h.flows.u_p_next))
            .collect(),
    }
}

#[test]
fn the_bus_stays_under_the_regulator_and_the_books_close_with_the_polarisation() {
    let mut sc = regulated();
    // OPTI2 is left out: a minute in a debug build; it evaluates the same DualNet.
    sc.strategies.run = vec![
        Strategy::BL1,
        Strategy::OPTI1,
        Strategy::RT1,
        Strategy::BL2,
        Strategy::RT2,
    ];
    let setup = sc.build("regulated.toml", Path::new(".")).unwrap();
    let st = study::run_keeping(&setup, true, &emsopt_core::progress::Silent).unwrap();
    assert!(st.failures.is_empty(), "{:?}", st.failures);
    let pol = setup.battery.polarisation.unwrap();
    for r in &st.results {
        let name = r.strategy.name();
        let t = r.run.totals();
        let residual = t.balance_residual_j() / t.fuel_j;
        assert!(residual.abs() < 1e-9, "{name}: books off by {residual:e}");
        assert!(
            t.battery_polarisation_j > 0.0,
            "{name}: the branches took no energy"
        );
        let flows = steps(&r.run);
        assert_eq!(flows.len(), setup.drive.len(), "{name}: a record per step");
        let mut u_p0 = [0.0; 2];
        let mut charged = 0;
        let mut delivering = 0;
        for (k, (f, u1)) in flows.iter().enumerate() {
            let u1 = *u1;
            let i = f.i_bat;
            let r0 = if i != 0.0 {
                f.p_bat_loss / (i * i)
            } else {
                0.0
            };
            // Each branch's exact recursion over the step (Δt = 1 s on this cycle).
            for (j, b) in pol.branches.iter().enumerate() {
                let rp = if i > 0.0 {
                    b.r_discharge_ohm
                } else {
                    b.r_charge_ohm
                };
                let e = (-1.0 / b.tau_s).exp();
                let want = u_p0[j] * e + rp * i * (1.0 - e);
                assert!(
                    (u1[j] - want).abs() < 1e-12,
                    "{name} step {k} branch {j}: U {} vs {want}",
                    u1[j]
                );
            }
            // The mean bus voltage is U_oc − R_0·I − Ū_p.
            assert!(
                (f.u_bat - (f.u_oc - r0 * i - f.u_p)).abs() < 1e-9,
                "{name} step {k}"
            );
            // While the alternator delivers short of a limit (its maximum, the engine's full
            // load), the bus is at or above the regulator's bottom.
            let step = setup.drive.view(k).step;
            let at_limit =
                f.i_alt >= step.i_alt_max - 1e-9 || f.t_ice >= step.t_ice_max * (1.0 - 1e-9) - 1e-9;
            if f.i_alt > 0.0 && !at_limit {
                assert!(
                    f.u_bat >= BOTTOM_V - 1e-9,
                    "{name} step {k}: {} V below {BOTTOM_V} V at {} A",
                    f.u_bat,
                    f.i_alt
                );
                delivering += 1;
            }
            // The highest voltage of the step is at one of its ends.
            let (start, end) = (u_p0[0] + u_p0[1], u1[0] + u1[1]);
            let top = (f.u_oc - r0 * i - start).max(f.u_oc - r0 * i - end);
            assert!(
                top <= TOP_V + 1e-9,
                "{name} step {k}: {top} V above {TOP_V} V"
            );
            if i < -1.0 {
                charged += 1;
            }
            assert!(
                (f.p_pol - f.u_p * i).abs() <= 1e-12 * (1.0 + f.p_pol.abs()),
                "{name} step {k}"
            );
            u_p0 = u1;
        }
        assert!(charged > 50, "{name}: only {charged} charging steps");
        assert!(
            delivering > 500,
            "{name}: the window's bottom checked at {delivering} steps"
        );
    }
}

#[test]
fn bl1_at_its_set_point_holds_the_bus_there_where_its_limits_allow() {
    let mut sc = regulated();
    sc.strategies.run = vec![Strategy::BL1];
    let setup = sc.build("regulated.toml", Path::new(".")).unwrap();
    let st = study::run_keeping(&setup, true, &emsopt_core::progress::Silent).unwrap();
    let flows: Vec<_> = steps(&st.results[0].run)
        .into_iter()
        .map(|(f, _)| f)
        .collect();
    let held = flows
        .iter()
        .filter(|f| (f.u_bat - 14.3).abs() < 1e-9)
        .count();
    for (k, f) in flows.iter().enumerate() {
        assert!(f.u_bat <= 14.3 + 1e-9, "step {k}: {} V", f.u_bat);
    }
    assert!(
        held * 2 > flows.len(),
        "the set point held at {held} of {} steps",
        flows.len()
    );
    // It recharges what the idle phases take: the paper's BL1 ends above its start.
    assert!(st.results[0].run.delta_soc() > 0.0);
}

/// A charge held at 14.8 V from 80 % SOC after a short discharge (the shape of the EN 50342-6
/// dynamic charge acceptance test), on the default battery, whose static acceptance cap is
/// off, so that only the regulator and the polarisation set the current: it starts high and keeps falling, and at
/// 10 s it lies within the public range of about 0.1–1 A/Ah. Prints the series that docs/model.md
/// shows (`cargo test -p emsopt-io --test regulated constant_voltage -- --nocapture`).
#[test]
fn a_constant_voltage_charge_decays_as_the_battery_polarises() {
    let sc = regulated();
    assert!(
        !sc.battery.charge_acceptance.enabled,
        "the static cap is off by default"
    );
    let setup = sc.build("regulated.toml", Path::new(".")).unwrap();
    let b = &setup.battery;
    let q_ah = b.capacity_as / 3600.0;
    let (mut soc, mut u_p) = (0.8, [0.0; 2]);
    // 30 s of a 0.5 A/Ah discharge.
    for _ in 0..30 {
        let at = b.at_step(soc, u_p, 1.0, f64::NEG_INFINITY, f64::INFINITY);
        let i = 0.5 * q_ah;
        u_p = at.pol.end(i);
        soc -= i / b.capacity_as;
    }
    let mut currents = Vec::new();
    for t in 1..=60 {
        let at = b.at_step(soc, u_p, 1.0, f64::NEG_INFINITY, 14.8);
        let i = -at.charge_limit_a;
        let top = at.start_voltage(i).max(at.end_voltage(i));
        assert!(
            (top - 14.8).abs() < 1e-9,
            "t = {t} s: the step's top {top} V"
        );
        currents.push(-i / q_ah);
        u_p = at.pol.end(i);
        soc -= b.charge_efficiency * i / b.capacity_as;
        if [1, 2, 5, 10, 20, 30, 60].contains(&t) {
            println!("t = {t:>2} s: {:.3} A/Ah ({:.1} A)", -i / q_ah, -i);
        }
    }
    // Falling all the way: the fast branch within seconds, the slow one over the minute.
    assert!(currents.windows(2).all(|w| w[1] < w[0]), "{currents:?}");
    let (at_10, at_60) = (currents[9], currents[59]);
    assert!((0.1..=1.0).contains(&at_10), "{at_10} A/Ah at 10 s");
    assert!(currents[0] > 2.0 * at_10, "{currents:?}");
    assert!(
        at_60 < 0.7 * at_10,
        "{at_60} A/Ah at 60 s after {at_10} at 10 s"
    );
}

/// Branches of zero resistance change nothing: every time series is the unpolarised
/// battery's, bit for bit (the polarised bus solve reduces exactly to the plain one).
#[test]
fn a_branch_of_zero_resistance_is_the_plain_battery_bit_for_bit() {
    let mut plain = Scenario::default();
    plain.battery.polarisation.enabled = false;
    plain.strategies.run = vec![Strategy::BL1, Strategy::RT1, Strategy::BL2, Strategy::RT2];
    let mut zero = plain.clone();
    zero.battery.polarisation.enabled = true;
    let p = &mut zero.battery.polarisation;
    (p.r_charge_ohm_ah, p.r_discharge_ohm_ah) = (0.0, 0.0);
    (p.slow_r_charge_ohm_ah, p.slow_r_discharge_ohm_ah) = (0.0, 0.0);
    let series = |sc: &Scenario| -> Vec<String> {
        let setup = sc.build("s.toml", Path::new(".")).unwrap();
        let st = study::run_keeping(&setup, true, &emsopt_core::progress::Silent).unwrap();
        st.results
            .iter()
            .map(|r| timeseries_csv(&setup, r))
            .collect()
    };
    assert_eq!(series(&plain), series(&zero));
}
