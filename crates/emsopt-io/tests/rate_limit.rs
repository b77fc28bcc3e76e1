//! The optional alternator rate limit (load-response control): every strategy of both
//! case studies raises the alternator current by at most `rate·Δt` per step (a fall is
//! free), it binds on the default scenario, it costs fuel; DP1 over SOC × current is the reference
//! under it, and DP2 refuses to run with it.

use emsopt_core::drive::{Drive, LoadProfile};
use emsopt_core::strategy::{Method, Strategy};
use emsopt_io::scenario::{Scenario, Setup};
use emsopt_io::study::{self, Run};
use std::path::Path;

const RATE_A_PER_S: f64 = 10.0;

/// The plant before the regulated net (`scenarios/assumptions/unregulated_plant.toml`),
/// where DP1 over SOC × current is the reference under the limit: DP1 carries the rate
/// limit's state or the polarisation's, not both.
fn unpolarised() -> Scenario {
    Scenario::parse(
        "unregulated_plant.toml",
        include_str!("../../../scenarios/assumptions/unregulated_plant.toml"),
    )
    .unwrap()
}

/// The unregulated plant (all six strategies) with the limit.
fn limited() -> Scenario {
    let mut s = unpolarised();
    s.alternator.current_rate_limit_a_per_s = Some(RATE_A_PER_S);
    s
}

/// `s` built, on the first 400 s of its cycle (with its first eSC bursts), to keep the
/// debug-build test short.
fn short(s: Scenario, label: &str) -> Setup {
    let mut setup = s.build(label, Path::new(".")).unwrap();
    let mut cycle = setup.cycle.clone();
    cycle.time_s.truncate(401);
    cycle.speed_mps.truncate(401);
    let aux = LoadProfile::ConstantPower(s.loads.aux.power_w.unwrap());
    let esc = LoadProfile::Generator(s.loads.esc.generator.generator());
    setup.drive = Drive::new(&setup.powertrain, &cycle, &aux, &esc).unwrap();
    setup.cycle = cycle;
    setup
}

/// The alternator currents of a result's steps.
fn currents(r: &study::StrategyResult) -> Vec<f64> {
    match &r.run {
        Run::Single(x) => x.history.iter().flatten().map(|h| h.flows.i_alt).collect(),
        Run::Dual(x) => x.history.iter().flatten().map(|h| h.flows.i_alt).collect(),
    }
}

fn largest_rise(i: &[f64]) -> f64 {
    i.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max)
}

#[test]
fn every_strategy_respects_the_rate_limit_and_it_costs_fuel() {
    let free = study::run(&short(unpolarised(), "free")).unwrap();
    let setup = short(limited(), "limited");
    assert!(setup.drive.steps.iter().any(|s| s.p_esc_w > 0.0));
    let dt = setup.drive.steps[0].dt_s;
    let run = study::run(&setup).unwrap();
    for (r, f) in run.results.iter().zip(&free.results) {
        assert_eq!(r.strategy, f.strategy);
        let rise = largest_rise(&currents(r));
        assert!(
            rise <= RATE_A_PER_S * dt + 1e-9,
            "{}: the alternator current rose {rise} A in one step",
            r.name()
        );
        if matches!(r.strategy.method, Method::Optimal | Method::LambdaControl) {
            // Free, the optimum switches far faster than 10 A/s: the limit binds.
            assert!(
                largest_rise(&currents(f)) > 2.0 * RATE_A_PER_S * dt,
                "{}",
                f.name()
            );
        }
    }
    // A constraint the optimum must respect cannot make it cheaper (at the same price of
    // stored energy).
    let lhv = setup.drive.lhv_j_per_kg;
    let (a, b) = (&run.results[1], &free.results[1]);
    assert_eq!(a.strategy, Strategy::OPTI1);
    let s = b.s().unwrap();
    let (ta, tb) = match (&a.run, &b.run) {
        (Run::Single(x), Run::Single(y)) => (x.totals, y.totals),
        _ => unreachable!("OPTI1 is case 1"),
    };
    assert!(
        ta.corrected_fuel_kg(s, lhv) > tb.corrected_fuel_kg(s, lhv),
        "limited {} kg vs free {} kg",
        ta.corrected_fuel_kg(s, lhv),
        tb.corrected_fuel_kg(s, lhv)
    );
}

#[test]
fn dp1_over_soc_and_current_is_the_reference_under_the_limit() {
    let mut s = limited();
    s.strategies.run = vec![Strategy::OPTI1, Strategy::RT1, Strategy::DP1];
    let setup = short(s.clone(), "limited");
    let dt = setup.drive.steps[0].dt_s;
    let run = study::run(&setup).unwrap();
    let lhv = setup.drive.lhv_j_per_kg;
    let price = run.results[0].s().unwrap();
    let fuel = |r: &study::StrategyResult| match &r.run {
        Run::Single(x) => x.totals.corrected_fuel_kg(price, lhv),
        Run::Dual(_) => unreachable!("case 1"),
    };
    let (opti, rt, dp) = (&run.results[0], &run.results[1], &run.results[2]);
    assert_eq!(dp.strategy, Strategy::DP1);
    let rise = largest_rise(&currents(dp));
    assert!(
        rise <= RATE_A_PER_S * dt + 1e-9,
        "DP1 rose {rise} A in a step"
    );
    // The global optimum of the limited problem: at or below OPTI1 (a constant co-state is
    // no longer exact with the previous current as a hidden state) and RT1, to its grid.
    assert!(
        fuel(dp) <= fuel(opti) * (1.0 + 1e-5),
        "DP {} OPTI1 {}",
        fuel(dp),
        fuel(opti)
    );
    assert!(fuel(dp) < fuel(rt));
    // And above the free problem's optimum: a constraint cannot make it cheaper.
    let mut free = unpolarised();
    free.strategies.run = vec![Strategy::DP1];
    let f = study::run(&short(free, "free")).unwrap();
    assert!(
        fuel(dp) > fuel(&f.results[0]),
        "limited {} free {}",
        fuel(dp),
        fuel(&f.results[0])
    );
    // A limit too loose to bind gives DP1's answer, to the two DPs' grids.
    let mut loose = s;
    loose.alternator.current_rate_limit_a_per_s = Some(1e6);
    loose.strategies.run = vec![Strategy::DP1];
    let l = study::run(&short(loose, "loose")).unwrap();
    let (a, b) = (fuel(&l.results[0]), fuel(&f.results[0]));
    assert!((a - b).abs() < 2e-4 * b, "loose {a} free {b}");
}

#[test]
fn dp2_refuses_the_rate_limit_and_a_bad_rate_is_named() {
    let mut s = limited();
    s.strategies.run = vec![Strategy::DP2];
    let setup = s.build("limited", Path::new(".")).unwrap();
    let run = study::run(&setup).unwrap();
    assert!(run.results.is_empty());
    let e = &run.failures[0];
    assert!(
        e.strategy == Strategy::DP2 && e.error.contains("rate limit"),
        "{e:?}"
    );
    let mut s = unpolarised();
    s.alternator.current_rate_limit_a_per_s = Some(-5.0);
    let e = s.build("bad", Path::new(".")).unwrap_err().to_string();
    assert!(
        e.contains("alternator.current_rate_limit_a_per_s") && e.contains("-5"),
        "{e}"
    );
}

/// Exhaustive search over the same candidate sets as the rate-limited DP (the current
/// grid's points inside each step's admissible interval, plus its floor and the rate
/// ceiling), with exact SOC: the minimum of fuel plus DP's terminal cost.
fn brute_force(
    net: emsopt_core::case1::single::Single,
    k: usize,
    soc: f64,
    prev: Option<f64>,
    grid: &[f64],
    terminal: &dyn Fn(f64) -> f64,
) -> f64 {
    if k == net.len() {
        return terminal(soc);
    }
    let p = net.point(k, soc);
    let p = prev.map_or(p, |i| p.after(i));
    let Ok((lo, hi)) = p.admissible() else {
        return f64::INFINITY;
    };
    let dt = p.view.step.dt_s;
    let mut best = f64::INFINITY;
    for u in [lo, hi]
        .into_iter()
        .chain(grid.iter().copied().filter(|&u| u > lo && u < hi))
    {
        let Some((m, ib)) = p.lean().fuel_and_charge(u) else {
            continue;
        };
        let next = soc - ib * dt / p.capacity_as();
        best = best.min(m * dt + brute_force(net, k + 1, next, Some(u), grid, terminal));
    }
    best
}

#[test]
fn dp1_over_soc_and_current_matches_a_brute_force_on_a_tiny_problem() {
    use emsopt_core::case1::dp_rate::{solve_dp_rate, DpRateSettings};
    use emsopt_core::case1::single::Single;
    let mut s = unpolarised();
    // 2 A/s: the limit binds at every rise on a 30 A current grid.
    s.alternator.current_rate_limit_a_per_s = Some(2.0);
    let mut setup = short(s.clone(), "tiny");
    let mut cycle = setup.cycle.clone();
    cycle.time_s.truncate(6);
    cycle.speed_mps.truncate(6);
    let aux = LoadProfile::ConstantPower(s.loads.aux.power_w.unwrap());
    let esc = LoadProfile::Generator(s.loads.esc.generator.generator());
    setup.drive = Drive::new(&setup.powertrain, &cycle, &aux, &esc).unwrap();
    let net = Single::new(&setup.drive, &setup.battery);
    let soc0 = s.initial.soc_case1_pct / 100.0;
    let st = DpRateSettings {
        soc_points: 4001,
        band: 0.0005,
        current_points: 6,
        ..s.strategies.dp_rate.settings()
    };
    let dp = solve_dp_rate(net, soc0, &st, &emsopt_core::progress::Silent).unwrap();
    let i_top = setup
        .drive
        .steps
        .iter()
        .map(|x| x.i_alt_max)
        .fold(0.0, f64::max);
    let grid: Vec<f64> = (0..6).map(|j| i_top * j as f64 / 5.0).collect();
    let b = &setup.battery;
    let u_oc = b.at(soc0).u_oc;
    let price = st.s_max * u_oc * b.capacity_as / setup.drive.lhv_j_per_kg;
    let kappa = price / (2.0 * st.end_tolerance);
    let terminal = |x: f64| kappa * (x - soc0) * (x - soc0);
    let exact = brute_force(net, 0, soc0, None, &grid, &terminal);
    assert!(exact.is_finite());
    // The forward pass picks one of the brute force's sequences: never below it, and equal
    // to it up to the cost-to-go's interpolation.
    let run =
        emsopt_core::case1::simulate::simulate_single(net, &mut dp.policy(), soc0, true).unwrap();
    let followed = run.totals.fuel_kg + terminal(run.soc_end);
    assert!(
        followed >= exact - 1e-12,
        "DP {followed} below the exhaustive {exact}"
    );
    assert!(
        followed - exact < 1e-6 * exact,
        "DP {followed} exhaustive {exact}"
    );
    assert!((dp.cost_at_start(soc0) - exact).abs() < 1e-4 * exact);
    let rise = largest_rise(&currents_of(&run));
    // The limit binds (the optimum rises by exactly the step allowed) and holds.
    assert!((rise - 2.0).abs() < 1e-9, "rose {rise} A");
}

fn currents_of(r: &emsopt_core::case1::simulate::SingleRun) -> Vec<f64> {
    r.history.iter().flatten().map(|h| h.flows.i_alt).collect()
}
