//! Fuel and pollutants in one cost (the paper's Remark 1): engines whose maps carry HC, CO
//! and NOx report them for every strategy; weights make the optimising strategies minimise
//! `fuel + Σ w_i·emission_i`.

use emsopt_core::strategy::Strategy;
use emsopt_io::output::Summary;
use emsopt_io::scenario::Scenario;
use emsopt_io::study::{self, Run};
use std::path::Path;

/// The default scenario on the SI63 engine (the Saturn 1.9 L with pollutant maps), with
/// a coarser DP1 grid so that a debug build runs it in seconds.
fn si63(strategies: &[Strategy], weights: (f64, f64, f64)) -> Scenario {
    let mut s = Scenario::default();
    s.engine.source = "SI63".into();
    s.engine.emission_weights.hc = weights.0;
    s.engine.emission_weights.co = weights.1;
    s.engine.emission_weights.nox = weights.2;
    s.strategies.run = strategies.to_vec();
    // The pollutants' pricing does not depend on the battery's polarisation; without it DP1
    // runs over SOC alone, fast enough for a debug build.
    s.battery.polarisation.enabled = false;
    s.strategies.dp.soc_points = 201;
    s.strategies.dp.control_points = 31;
    s
}

fn run(s: &Scenario) -> (emsopt_io::scenario::Setup, study::Study) {
    let setup = s.build("emissions", Path::new(".")).unwrap();
    let study = study::run(&setup).unwrap();
    assert!(study.failures.is_empty(), "{:?}", study.failures);
    (setup, study)
}

/// The pollutants' books close: each total is the sum of its rate over the steps, and no
/// pollutant is emitted while the fuel is cut; the cost is the fuel plus the weighted
/// pollutants.
#[test]
fn pollutant_totals_are_the_sum_of_their_rates_and_nothing_while_the_fuel_is_cut() {
    let w = (10.0, 2.0, 50.0);
    let (setup, st) = run(&si63(&[Strategy::BL1, Strategy::OPTI1, Strategy::BL2], w));
    assert!(setup.drive.has_emissions());
    for r in &st.results {
        let t = r.totals();
        let mut sums = [0.0; 3];
        let mut cut_steps = 0;
        let mut each = |fuel: f64, e: [f64; 3], cost: f64, dt: f64| {
            for (s, v) in sums.iter_mut().zip(e) {
                *s += v * dt;
            }
            if fuel == 0.0 {
                cut_steps += 1;
                assert_eq!(e, [0.0; 3], "a pollutant while the fuel is cut");
            }
            let want = fuel + w.0 * e[0] + w.1 * e[1] + w.2 * e[2];
            assert!(
                (cost - want).abs() <= 1e-12 * want.max(1e-9),
                "{cost} vs {want}"
            );
        };
        match &r.run {
            Run::Single(x) => {
                for (rec, s) in x.history.as_ref().unwrap().iter().zip(&setup.drive.steps) {
                    let b = rec.flows.bus;
                    each(b.fuel_rate, b.emissions, b.cost_rate, s.dt_s);
                }
            }
            Run::Dual(x) => {
                for (rec, s) in x.history.as_ref().unwrap().iter().zip(&setup.drive.steps) {
                    let b = rec.flows.bus;
                    each(b.fuel_rate, b.emissions, b.cost_rate, s.dt_s);
                }
            }
        }
        assert!(
            cut_steps > 50,
            "{}: {cut_steps} steps with the fuel cut",
            r.strategy
        );
        for (got, want) in t.emissions_kg.iter().zip(sums) {
            assert!((got - want).abs() <= 1e-12 * want, "{got} vs {want}");
            assert!(*got > 0.0);
        }
        let cost =
            t.fuel_kg + w.0 * t.emissions_kg[0] + w.1 * t.emissions_kg[1] + w.2 * t.emissions_kg[2];
        assert!((t.cost_kg - cost).abs() <= 1e-9 * cost);
    }
    let summary = Summary::new(&setup, &st);
    let bl1 = &summary.strategies[0];
    assert!(bl1.hc_g.is_some() && bl1.co_g.is_some() && bl1.nox_g.is_some());
    assert!(bl1.cost_g.unwrap() > bl1.fuel_g);
}

/// Pricing NOx heavily makes OPTI1 and DP1 trade fuel for NOx: less NOx, more fuel than
/// when they minimise fuel alone; the baseline, which optimises nothing, does not move.
#[test]
fn a_large_nox_weight_lowers_nox_and_raises_fuel() {
    let which = [Strategy::BL1, Strategy::OPTI1, Strategy::DP1];
    let (_, plain) = run(&si63(&which, (0.0, 0.0, 0.0)));
    let (_, priced) = run(&si63(&which, (0.0, 0.0, 200.0)));
    let get = |st: &study::Study, s: Strategy| {
        let r = st.results.iter().find(|r| r.strategy == s).unwrap();
        (
            r.totals().fuel_kg,
            r.totals().emissions_kg[2],
            r.run.delta_soc(),
        )
    };
    let (f0, n0, _) = get(&plain, Strategy::BL1);
    let (f1, n1, _) = get(&priced, Strategy::BL1);
    assert_eq!((f0, n0), (f1, n1), "the baseline does not optimise");
    for s in [Strategy::OPTI1, Strategy::DP1] {
        let (fuel_plain, nox_plain, ds_plain) = get(&plain, s);
        let (fuel_priced, nox_priced, ds_priced) = get(&priced, s);
        assert!(
            nox_priced < nox_plain,
            "{s}: NOx {nox_priced} kg priced, {nox_plain} kg not"
        );
        assert!(
            fuel_priced > fuel_plain,
            "{s}: fuel {fuel_priced} kg priced, {fuel_plain} kg not"
        );
        // Both end where they started (charge-sustaining), so the fuel is comparable.
        assert!(
            ds_plain.abs() < 1e-3 && ds_priced.abs() < 1e-3,
            "{ds_plain} {ds_priced}"
        );
    }
}

#[test]
fn weights_need_an_engine_with_pollutant_maps_and_must_be_finite_and_non_negative() {
    let mut s = si63(&[Strategy::BL1], (0.0, 0.0, 5.0));
    s.engine.source = "SI95".into();
    let e = s.build("w.toml", Path::new(".")).unwrap_err().to_string();
    assert!(
        e.contains("engine.emission_weights.nox") && e.contains("SI95") && e.contains("SI63"),
        "{e}"
    );
    let e = si63(&[Strategy::BL1], (-1.0, 0.0, 0.0))
        .build("w.toml", Path::new("."))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("engine.emission_weights.hc") && e.contains("-1"),
        "{e}"
    );
    // Without weights an engine without maps reports no pollutants and no cost.
    let (setup, st) = run(&{
        let mut d = Scenario::default();
        d.strategies.run = vec![Strategy::BL1];
        d
    });
    assert!(!setup.drive.has_emissions());
    let s = &Summary::new(&setup, &st).strategies[0];
    assert_eq!((s.hc_g, s.nox_g, s.cost_g), (None, None, None));
    // In TOML: a table of three weights, unknown keys refused.
    let e = Scenario::parse("w.toml", "[engine.emission_weights]\nsoot = 1.0\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("soot"), "{e}");
}
