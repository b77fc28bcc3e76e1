//! The regulated 14 V net with a polarising battery (spec §2, third revision): the bus stays
//! at or below the regulator's top at every instant of every step, the polarisation follows
//! its exact recursion, the energy books close with the branch's energy, BL1 at its set
//! point holds the bus there, and a constant-voltage charge decays as the battery polarises.
//! A branch of zero resistance is the unpolarised battery bit for bit.

use emsopt_core::strategy::Strategy;
use emsopt_io::output::timeseries_csv;
use emsopt_io::scenario::Scenario;
use emsopt_io::study::{self, Run};
use std::path::Path;

/// The regulator's top in these tests, V.
const TOP_V: f64 = 14.5;

/// The regulated net: BL1 at 14.3 V, BL2 with its rule (at a set point it drains the
/// supercapacitor below its floor during eSC bursts), RT2 with a stronger supercapacitor
/// reserve and no ceiling (as tuned for the unregulated plant, its ceiling at 14.95 V holds
/// the supercapacitor below the battery's highest voltage plus the margin, which the
/// regulated bus lifts to 14.6 V, and a burst then runs it under; its retuning comes with
/// the default switch, docs/model.md).
fn regulated() -> Scenario {
    let text = format!(
        "[alternator]\nregulator_max_v = {TOP_V}\n[battery.polarisation]\nenabled = true\n[strategies.bl1]\nsetpoint_v = 14.3\n[strategies.rt2.reserve]\nvoltage_v = 15.6\nkp = 20.0\n[strategies.rt2.ceiling]\nkp = 0.0\n"
    );
    Scenario::parse("regulated.toml", &text).unwrap()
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
        // BL2's rule has the alternator supply the bus load, no more: it never charges.
        if r.strategy != Strategy::BL2 {
            assert!(charged > 50, "{name}: only {charged} charging steps");
        }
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
/// dynamic charge acceptance test), the static acceptance cap lifted so that only the
/// regulator and the polarisation set the current: it starts high and keeps falling, and at
/// 10 s it lies within the public range of about 0.1–1 A/Ah. Prints the series that docs/model.md
/// shows (`cargo test -p emsopt-io --test regulated constant_voltage -- --nocapture`).
#[test]
fn a_constant_voltage_charge_decays_as_the_battery_polarises() {
    let mut sc = regulated();
    sc.battery.charge_acceptance.a_per_ah = vec![100.0; sc.battery.charge_acceptance.soc_pct.len()];
    let setup = sc.build("regulated.toml", Path::new(".")).unwrap();
    let b = &setup.battery;
    let q_ah = b.capacity_ah();
    let (mut soc, mut u_p) = (0.8, [0.0; 2]);
    // 30 s of a 0.5 A/Ah discharge.
    for _ in 0..30 {
        let at = b.at_step(soc, u_p, 1.0, f64::INFINITY);
        let i = 0.5 * q_ah;
        u_p = at.pol.end(i);
        soc -= i / b.capacity_as;
    }
    let mut currents = Vec::new();
    for t in 1..=60 {
        let at = b.at_step(soc, u_p, 1.0, 14.8);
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
