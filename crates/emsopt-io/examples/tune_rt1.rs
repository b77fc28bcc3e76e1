//! How the default RT1 gains were chosen: a grid search on cycles *other* than the
//! Artemis Rural Road the default scenario evaluates, so RT1 never sees its test cycle.
//!
//! Objective per gain set: mean over the training cycles of the corrected-fuel gap to
//! OPTI1 on that cycle (%, stored energy priced at OPTI1's equivalence factor), plus the
//! mean |ΔSOC| (% SOC) as a charge-sustaining penalty.
//!
//! Run: `cargo run --release -p emsopt-io --example tune_rt1`

use emsopt_core::case1::opti::solve_opti1;
use emsopt_core::case1::simulate::simulate_single;
use emsopt_core::case1::single::Single;
use emsopt_core::case1::Rt1;
use emsopt_core::lambda_control::PiGains;
use emsopt_io::scenario::{CycleSection, Scenario};
use std::path::Path;

const TRAINING: &[&str] = &["wltc_class3b", "nedc", "udds", "hwfet", "artemis_urban"];

fn main() {
    let base = Scenario::default();
    let soc0 = base.initial.soc_case1_pct / 100.0;
    let setups: Vec<_> = TRAINING
        .iter()
        .map(|c| {
            let s = Scenario {
                cycle: CycleSection {
                    source: (*c).into(),
                    ..CycleSection::default()
                },
                ..base.clone()
            };
            s.build(c, Path::new("."))
                .expect("training scenario builds")
        })
        .collect();
    let opti: Vec<(f64, f64)> = setups
        .iter()
        .map(|s| {
            let net = Single::new(&s.drive, &s.battery);
            let o = solve_opti1(net, soc0, &base.opti1_settings()).expect("OPTI1 solves");
            println!(
                "{:<14} OPTI1 s1 = {:.4}, ΔSOC = {:+.4} %",
                s.cycle.name,
                o.s1,
                o.run.delta_soc() * 100.0
            );
            (
                o.s1,
                o.run.totals.corrected_fuel_kg(o.s1, s.drive.lhv_j_per_kg),
            )
        })
        .collect();
    let mut best: Option<(f64, PiGains, f64, f64)> = None;
    for s0 in [3.0, 3.2, 3.4, 3.6, 3.8, 4.0] {
        for kp in [0.0, 10.0, 40.0, 80.0, 160.0, 320.0, 640.0, 1280.0, 2560.0] {
            for ki in [0.0, 0.003, 0.01, 0.03, 0.1, 0.3, 1.0] {
                let g = PiGains { s0, kp, ki };
                let (mut gap, mut dsoc) = (0.0, 0.0);
                for (s, &(price, o)) in setups.iter().zip(&opti) {
                    let net = Single::new(&s.drive, &s.battery);
                    let u = s.battery.at(soc0).u_oc;
                    let mut c = Rt1::new(g, soc0, u, s.battery.capacity_as, base.strategies.grid);
                    let r = simulate_single(net, &mut c, soc0, false).expect("RT1 runs");
                    gap +=
                        (r.totals.corrected_fuel_kg(price, s.drive.lhv_j_per_kg) / o - 1.0) * 100.0;
                    dsoc += r.delta_soc().abs() * 100.0;
                }
                let n = setups.len() as f64;
                let score = gap / n + dsoc / n;
                if best.is_none_or(|b| score < b.0) {
                    best = Some((score, g, gap / n, dsoc / n));
                }
            }
        }
    }
    if let Some((score, g, gap, dsoc)) = best {
        println!(
            "best: s0 = {}, kp = {}, ki = {}: mean gap to OPTI1 {gap:.3} %, mean |ΔSOC| {dsoc:.3} %, score {score:.3}",
            g.s0, g.kp, g.ki
        );
    }
}
