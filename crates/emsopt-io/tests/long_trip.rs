//! A three-hour trip (the bundled Artemis Rural Road driven ten times back to back): OPTI1's
//! shooting must treat trials that hit the SOC limits as bounds and converge, and every
//! case-1 strategy must finish, charge sustaining where it should be.

use emsopt_core::cycle::Cycle;
use emsopt_core::drive::{Drive, LoadProfile};
use emsopt_core::strategy::Strategy;
use emsopt_io::scenario::Scenario;
use emsopt_io::study::{self, Run};
use std::path::Path;

#[test]
fn a_three_hour_trip_runs_every_case1_strategy() {
    let mut s = Scenario::default();
    s.strategies.run = vec![Strategy::BL1, Strategy::OPTI1, Strategy::RT1];
    let mut setup = s.build("long", Path::new(".")).unwrap();
    let one = &setup.cycle;
    let (mut t, mut v) = (Vec::new(), Vec::new());
    let span = one.duration_s();
    for k in 0..10 {
        for (i, (&ti, &vi)) in one.time_s.iter().zip(&one.speed_mps).enumerate() {
            if k > 0 && i == 0 {
                continue; // the seam: the last sample of one lap is the first of the next
            }
            t.push(ti + k as f64 * span);
            v.push(vi);
        }
    }
    let cycle = Cycle::new("artemis_rural_road_x10", t, v, None, None, u8::MAX).unwrap();
    assert!(cycle.duration_s() > 3.0 * 3600.0);
    let aux = LoadProfile::ConstantPower(s.loads.aux.power_w.unwrap());
    let esc = LoadProfile::Generator(s.loads.esc.generator.generator());
    setup.drive = Drive::new(&setup.powertrain, &cycle, &aux, &esc).unwrap();
    setup.cycle = cycle;
    let run = study::run(&setup).unwrap();
    assert!(run.failures.is_empty(), "{:?}", run.failures);
    let names: Vec<&str> = run.results.iter().map(|r| r.name()).collect();
    assert_eq!(names, ["BL1", "OPTI1", "RT1"]);
    let opti = &run.results[1];
    assert_eq!(opti.converged(), Some(true));
    let dsoc = |r: &study::StrategyResult| match &r.run {
        Run::Single(x) => x.delta_soc(),
        Run::Dual(x) => x.delta_soc(),
    };
    assert!(dsoc(opti).abs() <= 1e-4, "OPTI1 ΔSOC {}", dsoc(opti));
    assert!(
        dsoc(&run.results[2]).abs() < 0.01,
        "RT1 ΔSOC {}",
        dsoc(&run.results[2])
    );
}

/// DP1 and DP2 with their cost-to-go checkpointed (a budget of 0 bytes) follow the same
/// policy as with the whole table, bit for bit, in a fraction of the memory.
#[test]
fn checkpointed_dp_is_the_whole_table_dp_bit_for_bit() {
    use emsopt_core::case1::single::Single;
    use emsopt_core::case2::dual::Dual;
    use emsopt_core::progress::Silent;
    use emsopt_core::{
        case1::dp::{solve_dp1_within, DpSettings},
        case2::dp::{solve_dp2_within, Dp2Settings},
    };
    use emsopt_core::{case1::simulate::simulate_single, case2::simulate::simulate_dual};
    let s = emsopt_io::scenario::Scenario::default()
        .build("t", std::path::Path::new("."))
        .unwrap();
    let net = Single::new(&s.drive, &s.battery);
    let st = DpSettings {
        soc_points: 101,
        control_points: 21,
        ..s.scenario.strategies.dp.settings()
    };
    let whole = solve_dp1_within(net, 0.8, &st, &Silent, usize::MAX).unwrap();
    let check = solve_dp1_within(net, 0.8, &st, &Silent, 0).unwrap();
    assert!(!whole.layers().checkpointed() && check.layers().checkpointed());
    assert!(check.layers().bytes() * 10 < whole.layers().bytes());
    let a = simulate_single(net, &mut whole.policy(), 0.8, true).unwrap();
    let b = simulate_single(net, &mut check.policy(), 0.8, true).unwrap();
    assert_eq!(a.history, b.history);
    assert_eq!(a.totals, b.totals);
    assert_eq!(
        whole.cost_at_start(0.8).to_bits(),
        check.cost_at_start(0.8).to_bits()
    );

    let sc = &s.scenario;
    let dual = Dual {
        drive: &s.drive,
        battery: &s.battery,
        supercap: &sc.supercap,
        dcdc: &sc.dcdc,
    };
    let st2 = Dp2Settings {
        soc_points: 11,
        u_c_points: 11,
        alt_points: 7,
        dc_points: 5,
        ..s.scenario.strategies.dp2.settings()
    };
    let u0 = sc.initial.supercap_voltage_v;
    let whole = solve_dp2_within(dual, 0.8, u0, &st2, &Silent, usize::MAX).unwrap();
    let check = solve_dp2_within(dual, 0.8, u0, &st2, &Silent, 0).unwrap();
    assert!(check.layers().checkpointed());
    let a = simulate_dual(dual, &mut whole.policy(), 0.8, u0, true).unwrap();
    let b = simulate_dual(dual, &mut check.policy(), 0.8, u0, true).unwrap();
    assert_eq!(a.history, b.history);
    assert_eq!(a.totals, b.totals);
}
