//! Case study 2 on the bundled default scenario: one 2-D minimisation, BL2, DP2, OPTI2, RT2.

use criterion::{criterion_group, criterion_main, Criterion};
use emsopt_core::case2::dual::Dual;
use emsopt_core::case2::minimise_dual;
use emsopt_core::case2::simulate::simulate_dual;
use emsopt_core::case2::{Bl2, Rt2};
use emsopt_core::hamiltonian::Costates;
use emsopt_io::scenario::Scenario;
use std::hint::black_box;
use std::path::Path;

fn benches(c: &mut Criterion) {
    let setup = Scenario::default()
        .build("default", Path::new("."))
        .expect("default builds");
    let sc = &setup.scenario;
    let net = Dual {
        drive: &setup.drive,
        battery: &setup.battery,
        supercap: &sc.supercap,
        dcdc: &sc.dcdc,
    };
    let (soc0, u0) = (
        sc.initial.soc_case2_pct / 100.0,
        sc.initial.supercap_voltage_v,
    );
    let k = setup
        .drive
        .steps
        .iter()
        .position(|s| s.time_s >= 300.0)
        .unwrap_or(0);
    let costates = Costates {
        lambda1: -3.3 * 12.8 * setup.battery.capacity_as,
        lambda2: -3.4 * u0 * sc.supercap.capacitance_f,
        lambda_d: 0.0,
    };
    let g = sc.strategies.grid2;
    c.bench_function(
        &format!(
            "minimise_dual: one step, {} x {} candidates",
            g.alt_points, g.dc_points
        ),
        |b| {
            b.iter(|| {
                let p = net.point(black_box(k), black_box(soc0), black_box(u0));
                minimise_dual(&p, &costates, &g)
            })
        },
    );
    c.bench_function("BL2 run (1081 steps)", |b| {
        b.iter(|| simulate_dual(net, &mut Bl2::new(sc.strategies.bl2), soc0, u0, false))
    });
    let dp = sc.strategies.dp2.settings();
    let mut group = c.benchmark_group("DP2");
    group.sample_size(10);
    group.bench_function(
        format!(
            "solve, {} x {} states, {} x {} controls, 1081 steps",
            dp.soc_points, dp.u_c_points, dp.alt_points, dp.dc_points
        ),
        |b| b.iter(|| emsopt_core::case2::dp::solve_dp2(net, soc0, u0, &dp).unwrap()),
    );
    group.finish();
    let st = sc.opti2_settings();
    let mut group = c.benchmark_group("OPTI2");
    group.sample_size(10);
    group.bench_function("solve (1081 steps, both end states converged)", |b| {
        b.iter(|| emsopt_core::case2::opti::solve_opti2(net, soc0, u0, &st))
    });
    group.finish();
    c.bench_function("RT2 run (1081 steps)", |b| {
        b.iter(|| {
            let mut ctl = Rt2::new(sc.strategies.rt2, &net.point(0, soc0, u0), 0.0, g);
            simulate_dual(net, &mut ctl, soc0, u0, false)
        })
    });
}

criterion_group!(case2, benches);
criterion_main!(case2);
