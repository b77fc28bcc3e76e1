//! How the default gains of RT2's supercapacitor loop and its reserve were chosen: a grid
//! search on cycles other than the Artemis Rural Road the default scenario evaluates. The
//! battery loop keeps RT1's gains.
//!
//! Objective per gain set: mean over the training cycles of the fuel corrected for both
//! stores' energy change, each at its own price on that cycle as the summary prices it (the
//! battery's at OPTI1's equivalence factor, the supercapacitor's at OPTI2's at the cycle's
//! end), plus 0.1 g per % of mean |ΔSOC_sc| (of the band) as a light charge-sustaining
//! penalty. A set qualifies only if it holds the supercapacitor as the paper's RT2 does,
//! |ΔSOC_sc| ≤ 3 % on every training cycle (a margin, so that the cycles it is not trained
//! on stay within the 5 % of the paper's RT2), and runs on every training cycle with the eSC
//! drawing 10 % more (a margin: RT2 cannot see a burst coming). Printed beside it: whether it runs with a module
//! of three quarters the capacitance (on the regulated bus no gains do), the share of its
//! DC/DC energy taken while the fuel is cut (a result, not a constraint), and the best set by
//! the objective alone.
//!
//! Run: `cargo run --release -p emsopt-io --example tune_rt2`

use emsopt_core::case1::single::Single;
use emsopt_core::case2::dual::Dual;
use emsopt_core::case2::simulate::simulate_dual;
use emsopt_core::case2::{Ceiling, Reserve, Rt2, Rt2Gains};
use emsopt_core::lambda_control::PiGains;
use emsopt_core::{case1::opti::solve_opti1, case2::opti::solve_opti2};
use emsopt_io::scenario::{CycleSection, Scenario};
use std::path::Path;

const TRAINING: &[&str] = &["wltc_class3b", "nedc", "udds", "hwfet", "artemis_urban"];

fn main() {
    let base = Scenario::default();
    let (soc1, soc2, u0) = (
        base.initial.soc_case1_pct / 100.0,
        base.initial.soc_case2_pct / 100.0,
        base.initial.supercap_voltage_v,
    );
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
    // The same cycles with the eSC drawing 10 % more (2200 W): a set must ride these bursts
    // too, a margin against loads a little above the assumed ones (RT2 cannot see a burst
    // coming, so its reserve is its only defence).
    let stronger: Vec<_> = TRAINING
        .iter()
        .map(|c| {
            let mut s = Scenario {
                cycle: CycleSection {
                    source: (*c).into(),
                    ..CycleSection::default()
                },
                ..base.clone()
            };
            s.loads.esc.generator.power_w *= 1.1;
            s.build(c, Path::new("."))
                .expect("training scenario builds")
        })
        .collect();
    let prices: Vec<(f64, f64)> = setups
        .iter()
        .map(|s| {
            let net = Single::new(&s.drive, &s.battery);
            let s1 = solve_opti1(net, soc1, &base.opti1_settings())
                .expect("OPTI1 solves")
                .s1;
            let dual = Dual {
                drive: &s.drive,
                battery: &s.battery,
                supercap: &base.supercap,
                dcdc: &base.dcdc,
            };
            let s2 = solve_opti2(dual, soc2, u0, &base.opti2_settings())
                .expect("OPTI2 solves")
                .s2_end;
            (s1, s2)
        })
        .collect();
    type Found = (f64, Rt2Gains, f64, f64, f64, f64);
    let mut best: Option<Found> = None;
    let mut free: Option<Found> = None;
    let mut sets = Vec::new();
    let off = Ceiling {
        kp: 0.0,
        ..Ceiling::default()
    };
    for s0 in [0.0, 0.8, 1.6, 2.0, 2.4, 2.8, 3.2, 3.6, 4.0] {
        for kp in [0.0, 5.0, 20.0, 80.0, 320.0, 1280.0] {
            for ki in [0.0, 0.002, 0.01, 0.05, 0.2] {
                sets.push((
                    PiGains { s0, kp, ki },
                    Reserve {
                        kp: 0.0,
                        ..Reserve::default()
                    },
                    off,
                ));
            }
        }
    }
    // The soft loops that leave the refilling to braking, each with a reserve below which
    // it refills while fuelled and a ceiling above which it stops taking braking energy.
    for s0 in [1.6, 2.0, 2.4] {
        for kp in [0.0, 5.0] {
            for ki in [0.0, 0.002] {
                // Above the floor the regulated bus sets (its top plus the margin, 15.1 V).
                for voltage_v in [15.5, 15.6, 15.65, 15.7, 15.75] {
                    for rkp in [20.0, 80.0, 320.0] {
                        let reserve = Reserve { voltage_v, kp: rkp };
                        sets.push((PiGains { s0, kp, ki }, reserve, off));
                        for cv in [15.8, 15.85, 15.9] {
                            for ckp in [80.0, 320.0] {
                                let ceiling = Ceiling {
                                    voltage_v: cv,
                                    kp: ckp,
                                };
                                sets.push((PiGains { s0, kp, ki }, reserve, ceiling));
                            }
                        }
                    }
                }
            }
        }
    }
    // Whether gains run RT2 through every cycle of `setups` with the supercapacitor `sc`.
    let runs_all = |setups: &[emsopt_io::scenario::Setup],
                    sc: &emsopt_core::supercap::Supercap,
                    gains: Rt2Gains| {
        setups.iter().all(|s| {
            let net = Dual {
                drive: &s.drive,
                battery: &s.battery,
                supercap: sc,
                dcdc: &base.dcdc,
            };
            let mut c = Rt2::new(gains, &net.point(0, soc2, u0), 0.0, base.strategies.grid2);
            simulate_dual(net, &mut c, soc2, u0, false).is_ok()
        })
    };
    let smaller = emsopt_core::supercap::Supercap {
        capacitance_f: 0.75 * base.supercap.capacitance_f,
        ..base.supercap.clone()
    };
    // Whether the gains also run every training cycle with a module of three quarters the
    // capacitance (375 F): a result printed, not a constraint. On the regulated bus a smaller
    // module holds little above the floor (the regulator's top plus the margin, 15.1 V):
    // 250 F hold 3.5 kJ even from 16 V, and an eSC burst takes 6 kJ of which the DC/DC gives
    // at most 2.7 kJ.
    let survives_smaller = |gains: Rt2Gains| runs_all(&setups, &smaller, gains);
    for (supercap, reserve, ceiling) in sets {
        let gains = Rt2Gains {
            battery: base.strategies.rt2.battery,
            supercap,
            reserve,
            ceiling,
        };
        let (mut fuel, mut dsc, mut ok, mut worst) = (0.0, 0.0, true, 0f64);
        let (mut dc_cut, mut dc_all) = (0.0, 0.0);
        for (s, &(s1, s2)) in setups.iter().zip(&prices) {
            let net = Dual {
                drive: &s.drive,
                battery: &s.battery,
                supercap: &base.supercap,
                dcdc: &base.dcdc,
            };
            let mut c = Rt2::new(gains, &net.point(0, soc2, u0), 0.0, base.strategies.grid2);
            match simulate_dual(net, &mut c, soc2, u0, false) {
                Ok(r) => {
                    fuel += r
                        .totals
                        .corrected_fuel_each_kg(s1, s2, s.drive.lhv_j_per_kg)
                        * 1e3;
                    let d = (base.supercap.soc(r.u_c_end) - base.supercap.soc(u0)).abs() * 100.0;
                    dsc += d;
                    worst = worst.max(d);
                    dc_cut += r.totals.dcdc_in_cut_j;
                    dc_all += r.totals.dcdc_in_j;
                }
                Err(_) => ok = false,
            }
        }
        if !ok {
            continue;
        }
        let n = setups.len() as f64;
        let score = fuel / n + 0.1 * dsc / n;
        let share = dc_cut / dc_all.max(1e-9) * 100.0;
        let this = (score, gains, fuel / n, dsc / n, share, worst);
        if free.is_none_or(|b| score < b.0) {
            free = Some(this);
        }
        let rides_stronger = || runs_all(&stronger, &base.supercap, gains);
        if worst <= 3.0 && best.is_none_or(|b| score < b.0) && rides_stronger() {
            best = Some(this);
        }
    }
    if let Some((_, g, ..)) = best {
        println!(
            "the chosen gains on a module of three quarters the capacitance: {}",
            if survives_smaller(g) {
                "run on every training cycle"
            } else {
                "fail on a training cycle (no gains hold a 375 F module above the regulated bus's floor through the bursts)"
            }
        );
    }
    for (what, found) in [
        (
            "default (best holding |ΔSOC_sc| ≤ 3 % on every training cycle, riding a 10 % stronger eSC)",
            best,
        ),
        ("best by the objective alone (for comparison)", free),
    ] {
        match found {
            Some((score, g, fuel, dsc, share, worst)) => println!(
                "{what} supercapacitor loop: s0 = {}, kp = {}, ki = {}, reserve below {} V with kp {}, ceiling above {} V with kp {}: mean corrected fuel {fuel:.3} g, mean |ΔSOC_sc| {dsc:.3} % (largest {worst:.2} %), DC/DC energy while the fuel is cut {share:.1} %, score {score:.3}",
                g.supercap.s0, g.supercap.kp, g.supercap.ki, g.reserve.voltage_v, g.reserve.kp,
                g.ceiling.voltage_v, g.ceiling.kp
            ),
            None => println!("{what}: no gain set qualifies on every training cycle"),
        }
    }
}
