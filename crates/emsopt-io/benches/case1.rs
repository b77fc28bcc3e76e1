//! Case study 1 on the bundled default scenario (Artemis Rural Road, 1081 steps):
//! one step's minimisation, one PMP pass, the OPTI1 solve, the RT1 run.

use criterion::{criterion_group, criterion_main, Criterion};
use emsopt_core::case1::minimise_single;
use emsopt_core::case1::opti::{single_pmp_for, solve_opti1};
use emsopt_core::case1::simulate::simulate_single;
use emsopt_core::case1::single::Single;
use emsopt_core::case1::{Bl1, Rt1};
use emsopt_core::hamiltonian::lambda_from_s;
use emsopt_core::kernel::TorqueFactorCache;
use emsopt_core::minimiser::SearchGrid;
use emsopt_io::scenario::Scenario;
use std::hint::black_box;
use std::path::Path;

fn benches(c: &mut Criterion) {
    let setup = Scenario::default()
        .build("default", Path::new("."))
        .expect("default builds");
    let sc = &setup.scenario;
    let plain = Single::new(&setup.drive, &setup.battery);
    let cache = TorqueFactorCache::new(&setup.drive, sc.strategies.grid.points);
    let net = plain.with_cache(&cache);
    let soc0 = sc.initial.soc_case1_pct / 100.0;
    let grid = SearchGrid {
        points: 100,
        refine_iterations: 0,
    };
    let u = setup.battery.at(soc0).u_oc;
    let lambda = lambda_from_s(3.34, u, setup.battery.capacity_as);

    // A step in traction with the alternator free to move (t = 300 s).
    let k = setup
        .drive
        .steps
        .iter()
        .position(|s| s.time_s >= 300.0)
        .unwrap_or(0);
    c.bench_function("minimise_single: one step, 100 candidates, no cache", |b| {
        b.iter(|| {
            let p = plain.point(black_box(k), black_box(soc0));
            minimise_single(&p, black_box(lambda), &grid)
        })
    });
    let computed = plain.with_computed_factors(grid.points);
    c.bench_function(
        "minimise_single: one step, 100 candidates, factors computed",
        |b| {
            b.iter(|| {
                let p = computed.point(black_box(k), black_box(soc0));
                minimise_single(&p, black_box(lambda), &grid)
            })
        },
    );
    let cache100 = TorqueFactorCache::new(&setup.drive, grid.points);
    let net100 = plain.with_cache(&cache100);
    c.bench_function("minimise_single: one step, 100 candidates, cached", |b| {
        b.iter(|| {
            let p = net100.point(black_box(k), black_box(soc0));
            minimise_single(&p, black_box(lambda), &grid)
        })
    });
    c.bench_function("BL1 run (1081 steps)", |b| {
        b.iter(|| simulate_single(net, &mut Bl1, soc0, false))
    });
    c.bench_function("PMP pass (1081 steps, 101 candidates)", |b| {
        b.iter(|| {
            let mut ctl = single_pmp_for(&net, soc0, black_box(3.34), sc.strategies.grid);
            simulate_single(net, &mut ctl, soc0, false)
        })
    });
    let mut envelope = emsopt_core::envelope::Envelope::with_capacity(64 * net.len());
    c.bench_function(
        "PMP pass recording its envelope (1081 steps, 101 candidates, every c)",
        |b| {
            b.iter(|| {
                envelope.start([f64::NEG_INFINITY, f64::INFINITY]);
                emsopt_core::case1::opti::envelope_pass(
                    net,
                    soc0,
                    3.34,
                    sc.strategies.grid,
                    &mut envelope,
                )
                .map(|r| r.soc_end)
            })
        },
    );
    c.bench_function("envelope root over every c (1081 steps)", |b| {
        let c0 = 3.34 * u;
        b.iter(|| envelope.root_near(black_box(c0), 0.0, 5e-5))
    });
    c.bench_function("RT1 run (1081 steps, 101 candidates)", |b| {
        b.iter(|| {
            let mut ctl = Rt1::new(
                sc.strategies.rt1,
                soc0,
                u,
                setup.battery.capacity_as,
                sc.strategies.grid,
            );
            simulate_single(net, &mut ctl, soc0, false)
        })
    });
    c.bench_function("RT1 run, cold: search cache built in", |b| {
        b.iter(|| {
            let cache = TorqueFactorCache::new(&setup.drive, sc.strategies.grid.points);
            let net = plain.with_cache(&cache);
            let mut ctl = Rt1::new(
                sc.strategies.rt1,
                soc0,
                u,
                setup.battery.capacity_as,
                sc.strategies.grid,
            );
            simulate_single(net, &mut ctl, soc0, false)
        })
    });
    c.bench_function("RT1 run, no search cache", |b| {
        b.iter(|| {
            let mut ctl = Rt1::new(
                sc.strategies.rt1,
                soc0,
                u,
                setup.battery.capacity_as,
                sc.strategies.grid,
            );
            simulate_single(plain, &mut ctl, soc0, false)
        })
    });
    let dp = sc.strategies.dp.settings();
    let mut group = c.benchmark_group("DP1");
    group.sample_size(10);
    group.bench_function(
        format!(
            "solve, {} SOC x {} controls x 1081 steps",
            dp.soc_points, dp.control_points
        ),
        |b| b.iter(|| emsopt_core::case1::dp::solve_dp1(net, soc0, &dp).unwrap()),
    );
    group.finish();
    let settings = sc.opti1_settings();
    c.bench_function("OPTI1 solve (shooting, every pass with history)", |b| {
        b.iter(|| solve_opti1(net, soc0, &settings))
    });
    c.bench_function("OPTI1 solve, cold: search cache built in", |b| {
        b.iter(|| solve_opti1(plain, soc0, &settings))
    });
    let by_envelope = emsopt_core::case1::opti::Opti1Settings {
        envelope_passes: 8,
        ..settings
    };
    c.bench_function(
        "OPTI1 solve, up to 8 envelope passes before the shooting",
        |b| b.iter(|| solve_opti1(net, soc0, &by_envelope)),
    );
}

criterion_group!(case1, benches);
criterion_main!(case1);
