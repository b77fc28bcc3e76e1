//! Tiny synthetic problems with flat battery tables, where the optimum can be found by
//! enumerating every control sequence.

use emsopt_core::alternator::ClawPoleModel;
use emsopt_core::battery::Battery;
use emsopt_core::case1::opti::{single_pmp_for, solve_opti1, Opti1Settings};
use emsopt_core::case1::simulate::simulate_single;
use emsopt_core::case1::single::Single;
use emsopt_core::case1::{Bl1, SingleController, SingleDecision};
use emsopt_core::cycle::{Cycle, MAX_GEAR};
use emsopt_core::drive::{Drive, LoadProfile, Powertrain};
use emsopt_core::engine::{Engine, EngineMap, EngineSpec};
use emsopt_core::gearbox::{Gearbox, ShiftRule};
use emsopt_core::hamiltonian::lambda_from_s;
use emsopt_core::minimiser::{Linspace, SearchGrid};
use emsopt_core::shooting::ShootingSettings;
use emsopt_core::table::{OutOfRange, Table1};
use emsopt_core::vehicle::Vehicle;

/// A convex fuel map (BSFC rising at low load), so that moving load has a real price.
pub fn engine() -> Engine {
    let speed: Vec<f64> = vec![50.0, 100.0, 200.0, 300.0, 450.0, 650.0];
    let torque: Vec<f64> = (0..=8).map(|j| 20.0 * j as f64).collect();
    let fuel = speed
        .iter()
        .flat_map(|&w| {
            torque.iter().map(move |&t| {
                (1.2e-4 + 2.3e-7 * t * w / 100.0 + 4e-10 * t * t * w / 100.0) * w / 100.0
            })
        })
        .collect();
    Engine::new(
        EngineMap {
            speed: speed.clone(),
            torque,
            fuel,
            emissions: None,
        },
        EngineSpec {
            name: "toy".into(),
            max_torque: (
                speed.clone(),
                vec![110.0, 130.0, 150.0, 155.0, 150.0, 140.0],
            ),
            min_torque: (speed, vec![-6.0, -10.0, -18.0, -28.0, -40.0, -55.0]),
            idle_speed: 85.0,
            fuel_cut_speed: 115.0,
            lhv_j_per_kg: 42.6e6,
            fuel_density_kg_m3: 749.0,
            zero_fuel: emsopt_core::engine::ZeroFuelTorque::ClosedThrottleTable,
            overrun: emsopt_core::engine::Overrun::ThrottleClosed,
        },
    )
    .unwrap()
}

pub fn battery(capacity_ah: f64) -> Battery {
    let soc = vec![0.0, 1.0];
    Battery {
        name: "flat".into(),
        ocv: Table1::new("ocv", soc.clone(), vec![12.6, 12.6], OutOfRange::Clamp).unwrap(),
        r_dis: Table1::new("rd", soc.clone(), vec![0.01, 0.01], OutOfRange::Clamp).unwrap(),
        r_chg: Table1::new("rc", soc.clone(), vec![0.012, 0.012], OutOfRange::Clamp).unwrap(),
        capacity_as: capacity_ah * 3600.0,
        soc_min: 0.05,
        soc_max: 0.99,
        current_min_a: -500.0,
        current_max_a: 500.0,
        // Falling with SOC (60 A for 0.5 Ah at 50 % SOC), binding in the brute-force checks
        // of case 1; charges stored at 90 %.
        charge_acceptance: Some(
            Table1::new("acc", soc, vec![200.0, 40.0], OutOfRange::Clamp).unwrap(),
        ),
        charge_efficiency: 0.9,
        polarisation: None,
    }
}

/// [`battery`] with a charge acceptance that never binds, for the case-2 enumerations
/// whose every control pair must stay feasible (case 2's acceptance is checked on the
/// default scenario).
pub fn roomy_battery(capacity_ah: f64) -> Battery {
    let b = battery(capacity_ah);
    Battery {
        charge_acceptance: b.charge_acceptance.map(|a| a.scaled(1e3)),
        ..b
    }
}

pub fn powertrain() -> Powertrain {
    Powertrain {
        vehicle: Vehicle::advisor_small_car(),
        gearbox: Gearbox::saturn_5speed(),
        shift: ShiftRule::eu_65_2012(),
        engine: engine(),
        alternator: ClawPoleModel::default().build(2.5).unwrap(),
    }
}

/// A cycle with traction, cruising, braking and a stop (km/h per second).
pub fn drive(speeds_kmh: &[f64]) -> Drive {
    let t: Vec<f64> = (0..speeds_kmh.len()).map(|i| i as f64).collect();
    let v: Vec<f64> = speeds_kmh.iter().map(|s| s / 3.6).collect();
    let c = Cycle::new("toy", t, v, None, None, MAX_GEAR).unwrap();
    Drive::new(
        &powertrain(),
        &c,
        &LoadProfile::Constant(40.0),
        &LoadProfile::Constant(0.0),
    )
    .unwrap()
}

/// Plays back a fixed sequence of grid indices.
struct Replay<'a> {
    idx: &'a [usize],
    points: usize,
}

impl SingleController for Replay<'_> {
    fn decide(
        &mut self,
        p: &emsopt_core::case1::SingleNet,
    ) -> Result<SingleDecision, emsopt_core::flows::Infeasible> {
        let (lo, hi) = p.admissible()?;
        let g = Linspace::new(lo, hi, self.points);
        let i = self.idx[p.k].min(g.n - 1);
        Ok(SingleDecision {
            i_alt: g.get(i),
            ..Default::default()
        })
    }
}

#[test]
fn pmp_equals_brute_force_on_a_tiny_problem() {
    // 7 steps, 4 candidate currents each: 4^7 = 16384 sequences.
    let d = drive(&[30.0, 40.0, 48.0, 50.0, 44.0, 32.0, 20.0, 12.0]);
    let b = battery(0.5); // a small battery, so ΔSOC is visible, its limits far away
    let net = Single::new(&d, &b);
    let points = 4;
    let grid = SearchGrid {
        points,
        refine_iterations: 0,
    };
    let soc0 = 0.5;
    let n = d.len();
    let mut fuel_soc = Vec::new();
    let mut idx = vec![0usize; n];
    loop {
        let mut c = Replay { idx: &idx, points };
        if let Ok(r) = simulate_single(net, &mut c, soc0, false) {
            fuel_soc.push((r.totals.fuel_kg, r.delta_soc()));
        }
        let mut k = 0;
        while k < n {
            idx[k] += 1;
            if idx[k] < points {
                break;
            }
            idx[k] = 0;
            k += 1;
        }
        if k == n {
            break;
        }
    }
    assert_eq!(fuel_soc.len(), points.pow(n as u32));
    // The charge acceptance shapes the candidates: at some step it, not the alternator,
    // sets the highest current.
    let binds = (0..n).any(|k| {
        let p = net.point(k, soc0);
        let (_, hi) = p.admissible().unwrap();
        p.i_bat_min > b.current_min_a && hi < p.view.step.i_alt_max - 1e-9
    });
    assert!(binds, "the toy's charge acceptance should bind somewhere");
    // For several co-states: PMP's sequence is the cheapest of all sequences that charge
    // at least as much as it does (Everett's theorem: exact for separable costs).
    let mut distinct = 0;
    let mut last = f64::NAN;
    for s in (0..16).map(|j| j as f64 * 0.125) {
        let mut c = single_pmp_for(&net, soc0, s, grid);
        let r = simulate_single(net, &mut c, soc0, false).unwrap();
        let best = cheapest_charging(&fuel_soc, r.delta_soc());
        assert!(
            (r.totals.fuel_kg - best).abs() <= 1e-12 * best,
            "s = {s}: PMP {} kg vs brute force {} kg",
            r.totals.fuel_kg,
            best
        );
        if r.delta_soc() != last {
            distinct += 1;
            last = r.delta_soc();
        }
    }
    assert!(
        distinct >= 3,
        "the co-states tried should give different trajectories"
    );
}

/// OPTI1 on the toys: bracket [2, 4], |ΔSOC| ≤ 1e-5, by `envelope_passes` passes then the
/// shooting.
fn opti1_settings(envelope_passes: usize) -> Opti1Settings {
    Opti1Settings {
        grid: SearchGrid::default(),
        shooting: ShootingSettings {
            initial_bracket: [2.0, 4.0],
            tolerance: 1e-5,
            max_evaluations: 100,
        },
        envelope_passes,
    }
}

#[test]
fn opti1_is_charge_sustaining_and_beats_the_baseline() {
    let speeds: Vec<f64> = (0..200)
        .map(|i| {
            let x = (i % 50) as f64;
            if x < 20.0 {
                x * 3.0
            } else if x < 35.0 {
                60.0
            } else {
                (60.0 - (x - 35.0) * 4.0).max(0.0)
            }
        })
        .collect();
    let d = drive(&speeds);
    let b = battery(2.0);
    let net = Single::new(&d, &b);
    // By the envelope passes and by the shooting alone.
    for envelope_passes in [8, 0] {
        let st = opti1_settings(envelope_passes);
        let o = solve_opti1(net, 0.6, &st).unwrap();
        let bl = simulate_single(net, &mut Bl1, 0.6, false).unwrap();
        assert!(o.run.delta_soc().abs() <= 1e-5 || o.other_side.is_some());
        let lhv = d.lhv_j_per_kg;
        let price = o.s1;
        assert!(
            o.run.totals.corrected_fuel_kg(price, lhv) < bl.totals.corrected_fuel_kg(price, lhv)
        );
        // λ1 and s1 agree with (45).
        assert!(
            (o.lambda1 - lambda_from_s(o.s1, 12.6, b.capacity_as)).abs() < 1e-6 * o.lambda1.abs()
        );
    }
}

/// A step no co-state can make feasible (a load burst beyond what the battery and the
/// alternator give together) after a standstill whose load drains the battery whatever the
/// co-state, so that every trial reaches it with its SOC below the start: OPTI1 reports that
/// step, as BL1 does, instead of taking the SOC reached there for a residual of one sign and
/// widening its bracket until it gives up.
#[test]
fn opti1_reports_the_plants_infeasibility_not_a_bracket() {
    let speeds: Vec<f64> = (0..200)
        .map(|i| {
            if i < 30 {
                0.0
            } else {
                ((i - 30) as f64 * 2.0).min(60.0)
            }
        })
        .collect();
    let t: Vec<f64> = (0..speeds.len()).map(|i| i as f64).collect();
    let aux: Vec<f64> = t
        .iter()
        .map(|&t| {
            if t < 30.0 {
                150.0
            } else if t == 33.0 {
                2000.0
            } else {
                40.0
            }
        })
        .collect();
    let c = Cycle::new(
        "toy",
        t.clone(),
        speeds.iter().map(|s| s / 3.6).collect(),
        None,
        None,
        MAX_GEAR,
    )
    .unwrap();
    let d = Drive::new(
        &powertrain(),
        &c,
        &LoadProfile::Series(t, aux),
        &LoadProfile::Constant(0.0),
    )
    .unwrap();
    let b = battery(2.0);
    let net = Single::new(&d, &b);
    let bl = simulate_single(net, &mut Bl1, 0.6, false).unwrap_err();
    assert!(
        matches!(bl, emsopt_core::Error::NoAdmissibleControl { time_s, .. } if time_s == 33.0),
        "{bl}"
    );
    for envelope_passes in [8, 0] {
        let st = opti1_settings(envelope_passes);
        let e = solve_opti1(net, 0.6, &st).expect_err("no control exists at t = 33 s");
        match &e {
            emsopt_core::Error::NoAdmissibleControl { time_s, soc, .. } => {
                assert_eq!(*time_s, 33.0, "{e}");
                assert!(*soc < 0.6 - 1e-5, "the standstill drained it: {e}");
            }
            _ => panic!("envelope_passes = {envelope_passes}: {e}"),
        }
    }
}

#[test]
fn hamiltonian_minimum_is_below_every_candidate() {
    use emsopt_core::case1::hamiltonian_single;
    use emsopt_core::case1::minimise_single;
    let d = drive(&[0.0, 10.0, 25.0, 40.0, 50.0, 50.0, 35.0, 20.0, 5.0, 0.0, 0.0]);
    let b = battery(60.0);
    let net = Single::new(&d, &b);
    for k in 0..d.len() {
        let p = net.point(k, 0.7);
        let (lo, hi) = p.admissible().unwrap();
        for s in [0.0, 2.0, 3.0, 8.0] {
            let lambda = lambda_from_s(s, 12.6, b.capacity_as);
            let h = |i: f64| {
                p.evaluate(i)
                    .ok()
                    .map(|f| hamiltonian_single(&f, lambda, d.lhv_j_per_kg, b.capacity_as))
            };
            let plain = minimise_single(
                &p,
                lambda,
                &SearchGrid {
                    points: 51,
                    refine_iterations: 0,
                },
            )
            .unwrap();
            let g = Linspace::new(lo, hi, 51);
            for j in 0..g.len() {
                if let Some(v) = h(g.get(j)) {
                    assert!(
                        plain.value <= v,
                        "step {k}, s {s}: {} > candidate {j}: {v}",
                        plain.value
                    );
                }
            }
            assert_eq!(h(plain.control), Some(plain.value));
            let refined = minimise_single(
                &p,
                lambda,
                &SearchGrid {
                    points: 51,
                    refine_iterations: 30,
                },
            )
            .unwrap();
            assert!(refined.value <= plain.value);
            assert!(refined.control >= lo && refined.control <= hi);
        }
    }
}

#[test]
fn dp_equals_brute_force_on_a_tiny_problem_with_any_thread_count() {
    use emsopt_core::case1::dp::{solve_dp1, DpSettings};
    let d = drive(&[30.0, 40.0, 48.0, 50.0, 44.0, 32.0, 20.0, 12.0]);
    let b = battery(0.5);
    let net = Single::new(&d, &b);
    let points = 4;
    let soc0 = 0.5;
    let st = DpSettings {
        soc_points: 8001,
        band: 0.45,
        control_points: points,
        s_max: 3.0,
        end_tolerance: 0.02,
    };
    // The same terminal cost DP uses: κ·ΔSOC², κ = s_max·U_oc·Q/(Q_lhv·2·δ).
    let kappa = st.s_max * 12.6 * b.capacity_as / d.lhv_j_per_kg / (2.0 * st.end_tolerance);
    let n = d.len();
    let mut best = f64::INFINITY;
    let mut idx = vec![0usize; n];
    loop {
        let mut c = Replay { idx: &idx, points };
        let r = simulate_single(net, &mut c, soc0, false).unwrap();
        best = best.min(r.totals.fuel_kg + kappa * r.delta_soc().powi(2));
        let mut k = 0;
        while k < n {
            idx[k] += 1;
            if idx[k] < points {
                break;
            }
            idx[k] = 0;
            k += 1;
        }
        if k == n {
            break;
        }
    }
    let dp = solve_dp1(net, soc0, &st).unwrap();
    let r = simulate_single(net, &mut dp.policy(), soc0, false).unwrap();
    let total = r.totals.fuel_kg + kappa * r.delta_soc().powi(2);
    assert!(
        total >= best - 1e-12 * best,
        "DP {total} below the brute-force optimum {best}"
    );
    assert!(
        total <= best * (1.0 + 1e-6),
        "DP {total} vs brute force {best}"
    );
    assert!(
        (dp.cost_at_start(soc0) - best).abs() <= 1e-4 * best,
        "{} vs {best}",
        dp.cost_at_start(soc0)
    );
    // One thread or many: the same bits.
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let dp1 = one.install(|| solve_dp1(net, soc0, &st)).unwrap();
    assert_eq!(dp1, dp);
}

/// Plays back a fixed sequence of (alternator, DC/DC) grid indices.
struct Replay2<'a> {
    idx: &'a [(usize, usize)],
    points: (usize, usize),
}

impl emsopt_core::case2::DualController for Replay2<'_> {
    fn decide(
        &mut self,
        p: &emsopt_core::case2::DualNet,
    ) -> Result<emsopt_core::case2::DualDecision, emsopt_core::flows::Infeasible> {
        let (lo, hi) = p.dc_range()?;
        let alt = Linspace::new(0.0, p.view.step.i_alt_max, self.points.0);
        let dc = Linspace::new(lo, hi, self.points.1);
        let (a, d) = self.idx[p.k];
        Ok(emsopt_core::case2::DualDecision {
            i_alt: alt.get(a.min(alt.n - 1)),
            i_dc: dc.get(d.min(dc.n - 1)),
            ..Default::default()
        })
    }
}

/// The 6-step drive of the tiny dual-storage problems: 40 A aux, 30 A eSC throughout.
fn tiny_dual_drive() -> Drive {
    let t: Vec<f64> = (0..6).map(|i| i as f64).collect();
    let v: Vec<f64> = [30.0, 42.0, 50.0, 46.0, 34.0, 22.0]
        .iter()
        .map(|s| s / 3.6)
        .collect();
    let c = Cycle::new("toy", t, v, None, None, MAX_GEAR).unwrap();
    Drive::new(
        &powertrain(),
        &c,
        &LoadProfile::Constant(40.0),
        &LoadProfile::Constant(30.0),
    )
    .unwrap()
}

#[test]
fn dual_minimum_is_the_first_lowest_candidate_in_alternator_outermost_order() {
    use emsopt_core::case2::dual::Dual;
    use emsopt_core::case2::hamiltonian_dual;
    use emsopt_core::case2::minimise_dual;
    use emsopt_core::hamiltonian::Costates;
    use emsopt_core::minimiser::DualSearchGrid;
    use emsopt_core::supercap::{Dcdc, Supercap};
    let d = tiny_dual_drive();
    let b = battery(60.0);
    let sc = Supercap {
        capacitance_f: 20.0,
        ..Supercap::default()
    };
    let dc = Dcdc::default();
    let net = Dual {
        drive: &d,
        battery: &b,
        supercap: &sc,
        dcdc: &dc,
    };
    let grid = DualSearchGrid {
        alt_points: 9,
        dc_points: 7,
    };
    let mut searched = 0;
    for k in 0..d.len() {
        // U_c from the hard floor, where few DC/DC currents are admissible, to the top.
        for (soc, u_c) in [(0.5, 13.05), (0.7, 13.6), (0.7, 14.8), (0.6, 16.4)] {
            let p = net.point(k, soc, u_c);
            let (Ok((dlo, dhi)), (alo, ahi)) = (p.dc_range(), p.alt_range()) else {
                continue;
            };
            let (alt, dcs) = (Linspace::new(alo, ahi, 9), Linspace::new(dlo, dhi, 7));
            for (s1, s2, lambda_d) in [
                (0.0, 0.0, 0.0),
                (2.5, 3.0, 0.0),
                (4.0, 1.0, 5.0),
                (3.0, 6.0, 0.0),
            ] {
                let c = Costates {
                    lambda1: lambda_from_s(s1, 12.6, b.capacity_as),
                    lambda2: -s2 * u_c * sc.capacitance_f,
                    lambda_d,
                };
                let h = |u: [f64; 2]| {
                    p.evaluate(u).ok().map(|f| {
                        let theta = sc.penalty(u_c);
                        hamiltonian_dual(
                            &f,
                            &c,
                            d.lhv_j_per_kg,
                            b.capacity_as,
                            sc.capacitance_f,
                            theta,
                        )
                    })
                };
                // One candidate at a time through the plant's own flows: the first lowest,
                // alternator current outermost.
                let mut want: Option<(f64, usize)> = None;
                for i in 0..alt.len() {
                    for j in 0..dcs.len() {
                        if let Some(v) = h([alt.get(i), dcs.get(j)]) {
                            if want.is_none_or(|(w, _)| v < w) {
                                want = Some((v, i * dcs.len() + j));
                            }
                        }
                    }
                }
                let got = minimise_dual(&p, &c, &grid)
                    .ok()
                    .map(|b| (b.value, b.index));
                assert_eq!(got, want, "step {k}, SOC {soc}, U_c {u_c}, s ({s1}, {s2})");
                searched += 1;
            }
        }
    }
    assert!(
        searched >= 40,
        "only {searched} searches had an admissible DC/DC range"
    );
}

#[test]
fn dp2_equals_brute_force_on_a_tiny_problem() {
    use emsopt_core::case2::dp::{solve_dp2, Dp2Settings};
    use emsopt_core::case2::dual::Dual;
    use emsopt_core::case2::simulate::simulate_dual;
    use emsopt_core::supercap::{Dcdc, Supercap};
    let d = tiny_dual_drive();
    let b = roomy_battery(0.5);
    let sc = Supercap {
        capacitance_f: 20.0,
        ..Supercap::default()
    };
    let dc = Dcdc::default();
    let net = Dual {
        drive: &d,
        battery: &b,
        supercap: &sc,
        dcdc: &dc,
    };
    let (soc0, u0) = (0.5, 14.8);
    // The supercapacitor's floor above the battery bends the cost-to-go near it: 301 points
    // per state left a 2e-5 gap to the enumeration, 601 close it below 1e-5.
    let st = Dp2Settings {
        soc_points: 601,
        band: 0.45,
        u_c_points: 601,
        alt_points: 3,
        dc_points: 3,
        s_max: 3.0,
        end_tolerance: 0.02,
        end_tolerance_v: 0.5,
    };
    let lhv = d.lhv_j_per_kg;
    let k1 = st.s_max * 12.6 * b.capacity_as / lhv / (2.0 * st.end_tolerance);
    let k2 = st.s_max * sc.capacitance_f * u0 / lhv / (2.0 * st.end_tolerance_v);
    let n = d.len();
    let all = dual_outcomes(net, soc0, u0);
    let count = all.len();
    let best = all
        .iter()
        .map(|&(f, ds, du)| f + k1 * ds.powi(2) + k2 * du.powi(2))
        .fold(f64::INFINITY, f64::min);
    assert_eq!(count, 9usize.pow(n as u32));
    let dp = solve_dp2(net, soc0, u0, &st).unwrap();
    let r = simulate_dual(net, &mut dp.policy(), soc0, u0, false).unwrap();
    let total = r.totals.fuel_kg + k1 * r.delta_soc().powi(2) + k2 * r.delta_u_c().powi(2);
    assert!(
        total >= best * (1.0 - 1e-12),
        "DP2 {total} below the brute-force optimum {best}"
    );
    assert!(
        total <= best * (1.0 + 1e-5),
        "DP2 {total} vs brute force {best}"
    );
    // One thread or several: the same bits (each thread's states share one scratch).
    for threads in [1, 3] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let again = pool.install(|| solve_dp2(net, soc0, u0, &st)).unwrap();
        assert!(again == dp, "{threads} threads");
    }
}

mod dp_property {
    use super::*;
    use emsopt_core::case1::dp::{solve_dp1, DpSettings};
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 64, .. ProptestConfig::default() })]
        #[test]
        fn dp_is_no_worse_than_any_random_feasible_policy(idx in prop::collection::vec(0usize..4, 7)) {
            let d = drive(&[30.0, 40.0, 48.0, 50.0, 44.0, 32.0, 20.0, 12.0]);
            let b = roomy_battery(0.5);
            let net = Single::new(&d, &b);
            let st = DpSettings { soc_points: 4001, band: 0.45, control_points: 4, s_max: 3.0, end_tolerance: 0.02 };
            let kappa = st.s_max * 12.6 * b.capacity_as / d.lhv_j_per_kg / (2.0 * st.end_tolerance);
            let dp = solve_dp1(net, 0.5, &st).unwrap();
            let r = simulate_single(net, &mut dp.policy(), 0.5, false).unwrap();
            let dp_total = r.totals.fuel_kg + kappa * r.delta_soc().powi(2);
            let mut c = Replay { idx: &idx, points: 4 };
            let q = simulate_single(net, &mut c, 0.5, false).unwrap();
            let total = q.totals.fuel_kg + kappa * q.delta_soc().powi(2);
            prop_assert!(dp_total <= total * (1.0 + 1e-9), "DP {dp_total} vs policy {total}");
        }
    }
}

mod monotone_property {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 48, .. ProptestConfig::default() })]
        /// ΔSOC(s1) never decreases: a higher price of stored charge never charges less.
        #[test]
        fn delta_soc_is_monotone_in_the_equivalence_factor(a in 0.0f64..8.0, b in 0.0f64..8.0, seed in 0u64..1000) {
            let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
            // A random trip of 30 s built from the seed.
            let mut x = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let mut v = vec![0.0f64];
            for _ in 0..30 {
                x ^= x << 13; x ^= x >> 7; x ^= x << 17;
                let acc = ((x % 3000) as f64 / 1000.0) - 1.5;
                let last = *v.last().unwrap();
                v.push((last + acc * 3.6).clamp(0.0, 90.0));
            }
            let d = drive(&v);
            let b = roomy_battery(2.0);
            let net = Single::new(&d, &b);
            let grid = SearchGrid::default();
            let run = |s: f64| {
                let mut c = single_pmp_for(&net, 0.6, s, grid);
                simulate_single(net, &mut c, 0.6, false).unwrap().delta_soc()
            };
            prop_assert!(run(lo) <= run(hi) + 1e-12, "ΔSOC({lo}) > ΔSOC({hi})");
        }
    }
}

/// Every 3 × 3-control sequence of the tiny dual-storage problem: `(fuel kg, ΔSOC, ΔU_c V)`.
fn dual_outcomes(net: emsopt_core::case2::dual::Dual, soc0: f64, u0: f64) -> Vec<(f64, f64, f64)> {
    use emsopt_core::case2::simulate::simulate_dual;
    let n = net.len();
    let mut out = Vec::new();
    let mut idx = vec![(0usize, 0usize); n];
    loop {
        let mut ctl = Replay2 {
            idx: &idx,
            points: (3, 3),
        };
        if let Ok(r) = simulate_dual(net, &mut ctl, soc0, u0, false) {
            out.push((r.totals.fuel_kg, r.delta_soc(), r.delta_u_c()));
        }
        let mut k = 0;
        while k < n {
            idx[k].1 += 1;
            if idx[k].1 == 3 {
                idx[k].1 = 0;
                idx[k].0 += 1;
            }
            if idx[k].0 < 3 {
                break;
            }
            idx[k] = (0, 0);
            k += 1;
        }
        if k == n {
            return out;
        }
    }
}

/// The cheapest of case-1 outcomes `(fuel, ΔSOC)` that end at least as charged as `ds`.
fn cheapest_charging(all: &[(f64, f64)], ds: f64) -> f64 {
    all.iter()
        .filter(|o| o.1 >= ds - 1e-15)
        .map(|o| o.0)
        .fold(f64::INFINITY, f64::min)
}

/// The cheapest sequence ending at least as charged as `(ds, du)` in both storages.
fn cheapest_dominating(all: &[(f64, f64, f64)], ds: f64, du: f64) -> f64 {
    all.iter()
        .filter(|o| o.1 >= ds - 1e-15 && o.2 >= du - 1e-12)
        .map(|o| o.0)
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn opti2_is_pareto_optimal_on_a_tiny_problem() {
    use emsopt_core::case2::dual::Dual;
    use emsopt_core::case2::opti::{dual_pmp_for, solve_opti2, Opti2Settings};
    use emsopt_core::case2::simulate::simulate_dual;
    use emsopt_core::minimiser::DualSearchGrid;
    use emsopt_core::supercap::{Dcdc, Supercap};
    let d = tiny_dual_drive();
    let b = roomy_battery(0.5);
    let sc = Supercap {
        capacitance_f: 200.0,
        ..Supercap::default()
    };
    let dc = Dcdc::default();
    let net = Dual {
        drive: &d,
        battery: &b,
        supercap: &sc,
        dcdc: &dc,
    };
    let (soc0, u0) = (0.5, 14.8);
    let all = dual_outcomes(net, soc0, u0);
    assert_eq!(all.len(), 9usize.pow(d.len() as u32));
    let grid = DualSearchGrid {
        alt_points: 3,
        dc_points: 3,
    };
    let st = Opti2Settings {
        grid,
        lambda_d: 0.0,
        battery: ShootingSettings {
            initial_bracket: [0.0, 6.0],
            tolerance: 1e-4,
            max_evaluations: 80,
        },
        supercap: ShootingSettings {
            initial_bracket: [0.0, 6.0],
            tolerance: 0.01,
            max_evaluations: 80,
        },
        s1_warm_half_width: 0.0,
        aim: true,
    };
    // PMP with λ2 following its dynamics is a necessary condition only; where no voltage
    // limit binds (200 F: 0.15 V a step) its runs lie on the brute-force Pareto front of
    // (fuel, ΔSOC, ΔU_c): no sequence ends with both storages at least as full for less
    // fuel. (With 20 F the limits bind and runs come within 0.05 % of the front: the
    // state-constraint multiplier is missing there, which OPTI2's splits supply.)
    let mut distinct = std::collections::BTreeSet::new();
    for s1 in [0.0, 1.0, 2.0, 3.0, 4.0, 6.0] {
        for s2 in [0.0, 2.0, 3.0, 4.0, 6.0] {
            let mut ctl = dual_pmp_for(&net, soc0, u0, (s1, s2), &st);
            let r = simulate_dual(net, &mut ctl, soc0, u0, false).unwrap();
            let best = cheapest_dominating(&all, r.delta_soc(), r.delta_u_c());
            assert_eq!(
                r.time_at_limits_s, 0.0,
                "the premise: no voltage limit binds"
            );
            assert!(
                r.totals.fuel_kg <= best * (1.0 + 1e-12),
                "s = ({s1}, {s2}): PMP2 {} kg, a sequence ending no emptier burns {best} kg",
                r.totals.fuel_kg
            );
            distinct.insert((r.delta_soc().to_bits(), r.delta_u_c().to_bits()));
        }
    }
    assert!(
        distinct.len() >= 4,
        "the co-states should give different runs"
    );
    let o = solve_opti2(net, soc0, u0, &st).unwrap();
    let best = cheapest_dominating(&all, o.run.delta_soc(), o.run.delta_u_c());
    assert!(
        o.run.totals.fuel_kg <= best * (1.0 + 1e-12),
        "OPTI2 {} kg (ΔSOC {}, ΔU_c {}), brute force {best} kg",
        o.run.totals.fuel_kg,
        o.run.delta_soc(),
        o.run.delta_u_c()
    );
}

/// DP1 over SOC × the polarisation (`dp_polarised`) on a polarising battery behind a
/// regulated bus, against every sequence of 4 candidate currents over 7 steps (4^7 = 16384
/// runs of the plant): its forward pass is one of those sequences, so it cannot beat the
/// best, and its grids' error (trilinear cost-to-go) keeps it within 2e-4 of it. Its
/// polarisation axes hold the branches' voltages along the winning run.
#[test]
fn dp_over_the_polarisation_equals_brute_force_on_a_tiny_problem() {
    use emsopt_core::battery::{Polarisation, RcBranch};
    use emsopt_core::case1::dp_polarised::{solve_dp_polarised, DpPolarisedSettings};
    let pt = Powertrain {
        alternator: ClawPoleModel::default()
            .build(2.5)
            .unwrap()
            .with_regulator(Some(12.0), Some(13.3))
            .unwrap(),
        ..powertrain()
    };
    let speeds = [30.0, 40.0, 48.0, 50.0, 44.0, 32.0, 20.0, 12.0];
    let t: Vec<f64> = (0..speeds.len()).map(|i| i as f64).collect();
    let v: Vec<f64> = speeds.iter().map(|s| s / 3.6).collect();
    let c = Cycle::new("toy", t, v, None, None, MAX_GEAR).unwrap();
    let d = Drive::new(
        &pt,
        &c,
        &LoadProfile::Constant(40.0),
        &LoadProfile::Constant(0.0),
    )
    .unwrap();
    let b = Battery {
        polarisation: Some(Polarisation {
            branches: [
                RcBranch {
                    r_charge_ohm: 0.02,
                    r_discharge_ohm: 0.004,
                    tau_s: 2.0,
                },
                RcBranch {
                    r_charge_ohm: 0.03,
                    r_discharge_ohm: 0.006,
                    tau_s: 10.0,
                },
            ],
        }),
        ..battery(0.5)
    };
    let net = Single::new(&d, &b);
    let soc0 = 0.6;
    let points = 4;
    let st = DpPolarisedSettings {
        soc_points: 601,
        band: 0.3,
        polarisation_points: 17,
        control_points: points,
        s_max: 3.0,
        end_tolerance: 0.02,
    };
    let kappa = st.s_max * 12.6 * b.capacity_as / d.lhv_j_per_kg / (2.0 * st.end_tolerance);
    let n = d.len();
    let mut best = (f64::INFINITY, Vec::new());
    let mut idx = vec![0usize; n];
    loop {
        let mut c = Replay { idx: &idx, points };
        if let Ok(r) = simulate_single(net, &mut c, soc0, true) {
            let total = r.totals.fuel_kg + kappa * r.delta_soc().powi(2);
            if total < best.0 {
                best = (
                    total,
                    r.history
                        .iter()
                        .flatten()
                        .map(|h| h.flows.u_p_next)
                        .collect(),
                );
            }
        }
        let mut k = 0;
        while k < n {
            idx[k] += 1;
            if idx[k] < points {
                break;
            }
            idx[k] = 0;
            k += 1;
        }
        if k == n {
            break;
        }
    }
    let dp = solve_dp_polarised(net, soc0, &st, &emsopt_core::progress::Silent).unwrap();
    let r = simulate_single(net, &mut dp.policy(), soc0, false).unwrap();
    let total = r.totals.fuel_kg + kappa * r.delta_soc().powi(2);
    eprintln!("DP {total} kg, brute force {} kg", best.0);
    assert!(
        total >= best.0 - 1e-12 * best.0,
        "DP {total} below the brute-force optimum {}",
        best.0
    );
    assert!(
        total <= best.0 * (1.0 + 2e-4),
        "DP {total} vs brute force {}",
        best.0
    );
    let grids = dp.polarisation_grids();
    for u in &best.1 {
        for (j, g) in grids.iter().enumerate() {
            assert!(
                u[j] >= g.lo && u[j] <= g.hi,
                "branch {j} at {} V outside its axis {}..{} V",
                u[j],
                g.lo,
                g.hi
            );
        }
    }
    // The polarisation matters here: the branches charge-polarise along the best run.
    assert!(best.1.iter().any(|u| u[0] < -0.05), "{:?}", best.1);
}

/// Start-stop on the toys: a 1 s delay, 1.5 s of idle fuel to restart.
fn toy_start_stop() -> emsopt_core::drive::StartStop {
    emsopt_core::drive::StartStop {
        delay_s: 1.0,
        min_soc: 0.3,
        min_cranking_voltage_v: 8.0,
        crank_current_a: 250.0,
        crank_duration_s: 0.4,
        restart_idle_s: 1.5,
        expected_standstill_s: 20.0,
        decision: emsopt_core::start_stop::StopDecision::Optimal,
    }
}

/// Plays back grid indices for the alternator and an engine mode per step.
struct ReplayModes<'a> {
    idx: &'a [usize],
    modes: &'a [EngineMode],
    points: usize,
}

impl SingleController for ReplayModes<'_> {
    fn decide(
        &mut self,
        p: &emsopt_core::case1::SingleNet,
    ) -> Result<SingleDecision, emsopt_core::flows::Infeasible> {
        Replay {
            idx: self.idx,
            points: self.points,
        }
        .decide(p)
    }

    fn engine_mode(
        &mut self,
        p: &emsopt_core::case1::SingleNet,
        _: &StopChoice<emsopt_core::case1::SingleFlows>,
    ) -> Result<EngineMode, emsopt_core::flows::Infeasible> {
        Ok(self.modes[p.k])
    }
}

use emsopt_core::start_stop::{EngineMode, StopChoice};

#[test]
fn pmp_with_start_stop_equals_brute_force_on_a_tiny_problem_with_one_stop() {
    // Two steps slowing down, five standing (four past the delay), one launching.
    let mut d = drive(&[20.0, 10.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 10.0]);
    d.start_stop = Some(toy_start_stop());
    let n = d.len();
    let eligible: Vec<usize> = (0..n).filter(|&k| d.may_stop(k, false).is_some()).collect();
    assert_eq!(eligible, vec![3, 4, 5, 6]);
    let b = roomy_battery(0.5);
    let net = Single::new(&d, &b);
    let points = 2;
    let grid = SearchGrid {
        points,
        refine_iterations: 0,
    };
    let soc0 = 0.5;
    // Every alternator sequence with every mode sequence of the eligible steps (the plant
    // refuses what the state machine does not allow: staying off at the last step,
    // running a stopped engine without a crank is a crank).
    let mut outcomes = Vec::new();
    let mut stopping = 0;
    let mut modes = vec![EngineMode::Running; n];
    let all = [EngineMode::Running, EngineMode::Off, EngineMode::Crank];
    for m in 0..all.len().pow(eligible.len() as u32) {
        let mut code = m;
        for &k in &eligible {
            modes[k] = all[code % all.len()];
            code /= all.len();
        }
        for c in 0..points.pow(n as u32) {
            let idx: Vec<usize> = (0..n)
                .map(|k| (c / points.pow(k as u32)) % points)
                .collect();
            let mut ctrl = ReplayModes {
                idx: &idx,
                modes: &modes,
                points,
            };
            if let Ok(r) = simulate_single(net, &mut ctrl, soc0, false) {
                let books = r.start_stop.unwrap();
                stopping += usize::from(books.stops > 0);
                // The books close with the engine stopped and cranked.
                let t = r.totals;
                assert!(t.balance_residual_j().abs() < 1e-9 * t.fuel_j, "{t:?}");
                outcomes.push((t.fuel_kg, r.delta_soc()));
            }
        }
    }
    assert!(stopping > 0 && stopping < outcomes.len());
    // For several co-states: PMP's run is the cheapest of all that end with at least its
    // charge (Everett's theorem on the separable problem: flat battery, standstill steps
    // alike), and it stops for the cheap co-states, not for the dear ones.
    let (mut stopped, mut idled) = (0, 0);
    for s in (0..24).map(|j| j as f64 * 0.5) {
        let mut c = single_pmp_for(&net, soc0, s, grid);
        let r = simulate_single(net, &mut c, soc0, false).unwrap();
        let best = cheapest_charging(&outcomes, r.delta_soc());
        assert!(
            (r.totals.fuel_kg - best).abs() <= 1e-12 * best,
            "s = {s}: PMP {} kg vs brute force {} kg",
            r.totals.fuel_kg,
            best
        );
        if r.start_stop.unwrap().stops > 0 {
            stopped += 1;
        } else {
            idled += 1;
        }
    }
    assert!(stopped > 0 && idled > 0, "stopped {stopped}, idled {idled}");
}

#[test]
fn a_stop_runs_the_net_from_the_battery_and_the_crank_dips_the_bus() {
    let mut d = drive(&[20.0, 10.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 10.0]);
    let ss = toy_start_stop();
    d.start_stop = Some(ss);
    let b = roomy_battery(0.5);
    let net = Single::new(&d, &b);
    let soc0 = 0.5;
    let r = simulate_single(net, &mut Bl1, soc0, true).unwrap();
    let h = r.history.as_ref().unwrap();
    let modes: Vec<EngineMode> = h.iter().map(|x| x.engine).collect();
    use EngineMode::{Crank, Off, Running};
    assert_eq!(
        modes,
        [Running, Running, Running, Off, Off, Off, Crank, Running]
    );
    let q = b.capacity_as;
    for (k, x) in h.iter().enumerate() {
        let f = &x.flows;
        if x.engine.is_stopped() {
            // No fuel but the restart's, no alternator: the battery carries the loads (and
            // the starter's mean current when cranking).
            let crank = if x.engine == Crank { 100.0 } else { 0.0 };
            assert_eq!(f.i_alt, 0.0);
            assert!((f.i_bat - (40.0 + crank)).abs() < 1e-12, "{k}: {}", f.i_bat);
            assert!((x.soc - f.soc_next - f.i_bat / q).abs() < 1e-15);
            let idle = net.point(k, x.soc).view.fuel_rate(0.0);
            let expect = if x.engine == Crank { 1.5 * idle } else { 0.0 };
            assert!((f.fuel_rate - expect).abs() < 1e-18, "{k}");
        }
    }
    let books = r.start_stop.unwrap();
    assert_eq!(books.stops, 1);
    assert!((books.engine_off_s - 3.6).abs() < 1e-12);
    // 12.6 V − 10 mΩ · (40 A + 250 A), and the starter's energy at the step's mean bus.
    let u = books.min_cranking_voltage_v.unwrap();
    assert!((u - (12.6 - 0.01 * 290.0)).abs() < 1e-12, "{u}");
    let u_bus = h[6].flows.u_bat;
    assert!((books.cranking_j - u_bus * 250.0 * 0.4).abs() < 1e-9);
    // A floor above the dip: the engine may not stop at all (staying off needs a crank
    // that keeps the floor), so BL1 idles through.
    d.start_stop = Some(emsopt_core::drive::StartStop {
        min_cranking_voltage_v: 10.0,
        ..ss
    });
    let net = Single::new(&d, &b);
    let r = simulate_single(net, &mut Bl1, soc0, true).unwrap();
    assert_eq!(r.start_stop.unwrap().stops, 0);
    // Below the rule's SOC floor, BL1 does not stop either.
    d.start_stop = Some(emsopt_core::drive::StartStop { min_soc: 0.6, ..ss });
    let net = Single::new(&d, &b);
    let r = simulate_single(net, &mut Bl1, soc0, true).unwrap();
    assert_eq!(r.start_stop.unwrap().stops, 0);
}

/// Plays back (alternator, DC/DC) grid indices and an engine mode per step.
struct ReplayModes2<'a> {
    idx: &'a [(usize, usize)],
    modes: &'a [EngineMode],
    points: (usize, usize),
}

impl emsopt_core::case2::DualController for ReplayModes2<'_> {
    fn decide(
        &mut self,
        p: &emsopt_core::case2::DualNet,
    ) -> Result<emsopt_core::case2::DualDecision, emsopt_core::flows::Infeasible> {
        Replay2 {
            idx: self.idx,
            points: self.points,
        }
        .decide(p)
    }

    fn engine_mode(
        &mut self,
        p: &emsopt_core::case2::DualNet,
        _: &StopChoice<emsopt_core::case2::DualFlows>,
    ) -> Result<EngineMode, emsopt_core::flows::Infeasible> {
        Ok(self.modes[p.k])
    }
}

#[test]
fn pmp2_with_start_stop_is_pareto_optimal_on_a_tiny_problem_with_one_stop() {
    use emsopt_core::case2::dual::Dual;
    use emsopt_core::case2::opti::{dual_pmp_for, Opti2Settings};
    use emsopt_core::case2::simulate::simulate_dual;
    use emsopt_core::minimiser::DualSearchGrid;
    use emsopt_core::supercap::{Dcdc, Supercap};
    // One step slowing down, four standing (three past the delay), one launching; the eSC
    // draws 10 A throughout, from the supercapacitor alone while the engine is stopped.
    let speeds = [20.0, 0.0, 0.0, 0.0, 0.0, 0.0, 10.0];
    let t: Vec<f64> = (0..speeds.len()).map(|i| i as f64).collect();
    let v: Vec<f64> = speeds.iter().map(|s| s / 3.6).collect();
    let c = Cycle::new("toy", t, v, None, None, MAX_GEAR).unwrap();
    let mut d = Drive::new(
        &powertrain(),
        &c,
        &LoadProfile::Constant(40.0),
        &LoadProfile::Constant(10.0),
    )
    .unwrap();
    d.start_stop = Some(toy_start_stop());
    let n = d.len();
    let eligible: Vec<usize> = (0..n).filter(|&k| d.may_stop(k, false).is_some()).collect();
    assert_eq!(eligible, vec![2, 3, 4]);
    let b = roomy_battery(0.5);
    let sc = Supercap {
        capacitance_f: 200.0,
        ..Supercap::default()
    };
    let dc = Dcdc::default();
    let net = Dual {
        drive: &d,
        battery: &b,
        supercap: &sc,
        dcdc: &dc,
    };
    let (soc0, u0) = (0.5, 14.8);
    let points = (2, 2);
    // Every control sequence with every mode sequence of the eligible steps.
    let mut all = Vec::new();
    let (mut stopping, mut idx, mut modes) = (0, vec![(0, 0); n], vec![EngineMode::Running; n]);
    let mut stops = Vec::new();
    let kinds = [EngineMode::Running, EngineMode::Off, EngineMode::Crank];
    for m in 0..kinds.len().pow(eligible.len() as u32) {
        let mut code = m;
        for &k in &eligible {
            modes[k] = kinds[code % kinds.len()];
            code /= kinds.len();
        }
        for c in 0..4usize.pow(n as u32) {
            for (k, x) in idx.iter_mut().enumerate() {
                let j = (c / 4usize.pow(k as u32)) % 4;
                *x = (j / 2, j % 2);
            }
            let mut ctl = ReplayModes2 {
                idx: &idx,
                modes: &modes,
                points,
            };
            if let Ok(r) = simulate_dual(net, &mut ctl, soc0, u0, true) {
                let books = r.start_stop.unwrap();
                stopping += usize::from(books.stops > 0);
                let t = r.totals;
                assert!(t.balance_residual_j().abs() < 1e-9 * t.fuel_j, "{t:?}");
                // Stopped, the DC/DC is idle and the supercapacitor alone feeds the eSC.
                for x in r.history.as_ref().unwrap() {
                    if x.engine.is_stopped() {
                        assert_eq!((x.flows.i_alt, x.flows.i_dc_out), (0.0, 0.0));
                        assert_eq!(x.flows.i_sc, 10.0);
                    }
                }
                all.push((t.fuel_kg, r.delta_soc(), r.delta_u_c()));
                stops.push(books.stops);
            }
        }
    }
    assert!(
        stopping > 0 && stopping < all.len(),
        "{stopping} of {}",
        all.len()
    );
    let st = Opti2Settings {
        grid: DualSearchGrid {
            alt_points: 2,
            dc_points: 2,
        },
        lambda_d: 0.0,
        battery: ShootingSettings {
            initial_bracket: [0.0, 6.0],
            tolerance: 1e-4,
            max_evaluations: 80,
        },
        supercap: ShootingSettings {
            initial_bracket: [0.0, 6.0],
            tolerance: 0.01,
            max_evaluations: 80,
        },
        s1_warm_half_width: 0.0,
        aim: true,
    };
    // PMP2 deciding the stops by its Hamiltonian: no sequence (controls and stops) ends with
    // both storages at least as full for less fuel; it stops for cheap co-states only.
    let (mut stopped, mut idled) = (0, 0);
    for s1 in [0.0, 1.0, 2.0, 3.0, 4.0, 6.0, 8.0] {
        for s2 in [0.0, 3.0, 6.0] {
            let mut ctl = dual_pmp_for(&net, soc0, u0, (s1, s2), &st);
            let r = simulate_dual(net, &mut ctl, soc0, u0, false).unwrap();
            let best = cheapest_dominating(&all, r.delta_soc(), r.delta_u_c());
            assert!(
                r.totals.fuel_kg <= best * (1.0 + 1e-12),
                "s = ({s1}, {s2}): PMP2 {} kg, a sequence ending no emptier burns {best} kg",
                r.totals.fuel_kg
            );
            if r.start_stop.unwrap().stops > 0 {
                stopped += 1;
            } else {
                idled += 1;
            }
        }
    }
    assert!(stopped > 0 && idled > 0, "stopped {stopped}, idled {idled}");
    // DP2 over SOC × U_c × the engine's state: the best of every sequence, stops included,
    // by fuel and DP2's terminal cost.
    use emsopt_core::case2::dp::{solve_dp2, Dp2Settings};
    let dst = Dp2Settings {
        soc_points: 601,
        band: 0.45,
        u_c_points: 601,
        alt_points: 2,
        dc_points: 2,
        s_max: 3.0,
        end_tolerance: 0.02,
        end_tolerance_v: 0.5,
    };
    let lhv = d.lhv_j_per_kg;
    let k1 = dst.s_max * 12.6 * b.capacity_as / lhv / (2.0 * dst.end_tolerance);
    let k2 = dst.s_max * sc.capacitance_f * u0 / lhv / (2.0 * dst.end_tolerance_v);
    let cost = |(f, ds, du): (f64, f64, f64)| f + k1 * ds * ds + k2 * du * du;
    let (best, best_stops) = all
        .iter()
        .zip(&stops)
        .map(|(&o, &n)| (cost(o), n))
        .fold((f64::INFINITY, 0), |a, o| if o.0 < a.0 { o } else { a });
    assert!(best_stops > 0, "the premise: the best sequence stops");
    let dp = solve_dp2(net, soc0, u0, &dst).unwrap();
    let r = simulate_dual(net, &mut dp.policy(), soc0, u0, false).unwrap();
    let total = cost((r.totals.fuel_kg, r.delta_soc(), r.delta_u_c()));
    assert!(
        total >= best * (1.0 - 1e-12),
        "DP2 {total} below the brute force {best}"
    );
    assert!(
        total <= best * (1.0 + 1e-5),
        "DP2 {total} vs brute force {best}"
    );
    assert_eq!(r.start_stop.unwrap().stops, best_stops);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    assert!(one.install(|| solve_dp2(net, soc0, u0, &dst)).unwrap() == dp);
}

/// Every alternator sequence (`points` a step) with every mode sequence of the stop's
/// eligible steps: `(fuel + κ·ΔSOC², stops)` of each feasible run, its books closing.
fn start_stop_totals(net: Single, soc0: f64, points: usize, kappa: f64) -> Vec<(f64, usize)> {
    let n = net.len();
    let eligible: Vec<usize> = (0..n)
        .filter(|&k| net.drive.may_stop(k, false).is_some())
        .collect();
    let all = [EngineMode::Running, EngineMode::Off, EngineMode::Crank];
    let mut modes = vec![EngineMode::Running; n];
    let mut out = Vec::new();
    for m in 0..all.len().pow(eligible.len() as u32) {
        let mut code = m;
        for &k in &eligible {
            modes[k] = all[code % all.len()];
            code /= all.len();
        }
        for c in 0..points.pow(n as u32) {
            let idx: Vec<usize> = (0..n)
                .map(|k| (c / points.pow(k as u32)) % points)
                .collect();
            let mut ctrl = ReplayModes {
                idx: &idx,
                modes: &modes,
                points,
            };
            if let Ok(r) = simulate_single(net, &mut ctrl, soc0, false) {
                let t = r.totals;
                assert!(t.balance_residual_j().abs() < 1e-9 * t.fuel_j, "{t:?}");
                out.push((
                    t.fuel_kg + kappa * r.delta_soc().powi(2),
                    r.start_stop.unwrap().stops,
                ));
            }
        }
    }
    out
}

#[test]
fn dp1_with_start_stop_equals_brute_force_on_a_tiny_problem_with_one_stop() {
    use emsopt_core::case1::dp::{solve_dp1, DpSettings};
    let mut d = drive(&[20.0, 10.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 10.0]);
    let b = roomy_battery(0.5);
    let soc0 = 0.5;
    let points = 2;
    for (restart_idle_s, stops) in [(1.5, true), (8.0, false)] {
        // A cheap restart is worth a stop; one of 8 s of idle fuel is not, over 4 s off.
        d.start_stop = Some(emsopt_core::drive::StartStop {
            restart_idle_s,
            ..toy_start_stop()
        });
        let net = Single::new(&d, &b);
        let st = DpSettings {
            soc_points: 8001,
            band: 0.45,
            control_points: points,
            s_max: 3.0,
            end_tolerance: 0.02,
        };
        let kappa = st.s_max * 12.6 * b.capacity_as / d.lhv_j_per_kg / (2.0 * st.end_tolerance);
        let all = start_stop_totals(net, soc0, points, kappa);
        let best = all
            .iter()
            .copied()
            .fold((f64::INFINITY, 0), |a, o| if o.0 < a.0 { o } else { a });
        assert_eq!(best.1 > 0, stops, "the brute force's best {best:?}");
        let dp = solve_dp1(net, soc0, &st).unwrap();
        let r = simulate_single(net, &mut dp.policy(), soc0, false).unwrap();
        let total = r.totals.fuel_kg + kappa * r.delta_soc().powi(2);
        assert!(
            total >= best.0 - 1e-12 * best.0,
            "DP {total} below the brute force {best:?}"
        );
        assert!(
            total <= best.0 * (1.0 + 1e-6),
            "DP {total} vs brute force {best:?}"
        );
        assert_eq!(
            r.start_stop.unwrap().stops,
            best.1,
            "restart {restart_idle_s} s"
        );
        assert!((dp.cost_at_start(soc0) - best.0).abs() <= 1e-4 * best.0);
        // One thread or many: the same bits.
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        assert_eq!(one.install(|| solve_dp1(net, soc0, &st)).unwrap(), dp);
    }
}

#[test]
fn dp_over_the_polarisation_with_start_stop_equals_brute_force_on_a_tiny_problem() {
    use emsopt_core::battery::{Polarisation, RcBranch};
    use emsopt_core::case1::dp_polarised::{solve_dp_polarised, DpPolarisedSettings};
    let pt = Powertrain {
        alternator: ClawPoleModel::default()
            .build(2.5)
            .unwrap()
            .with_regulator(Some(12.0), Some(13.3))
            .unwrap(),
        ..powertrain()
    };
    let speeds = [20.0, 10.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 10.0];
    let t: Vec<f64> = (0..speeds.len()).map(|i| i as f64).collect();
    let v: Vec<f64> = speeds.iter().map(|s| s / 3.6).collect();
    let c = Cycle::new("toy", t, v, None, None, MAX_GEAR).unwrap();
    let mut d = Drive::new(
        &pt,
        &c,
        &LoadProfile::Constant(40.0),
        &LoadProfile::Constant(0.0),
    )
    .unwrap();
    d.start_stop = Some(toy_start_stop());
    let b = Battery {
        polarisation: Some(Polarisation {
            branches: [
                RcBranch {
                    r_charge_ohm: 0.02,
                    r_discharge_ohm: 0.004,
                    tau_s: 2.0,
                },
                RcBranch {
                    r_charge_ohm: 0.03,
                    r_discharge_ohm: 0.006,
                    tau_s: 10.0,
                },
            ],
        }),
        ..roomy_battery(0.5)
    };
    let net = Single::new(&d, &b);
    let soc0 = 0.6;
    let points = 2;
    let st = DpPolarisedSettings {
        soc_points: 601,
        band: 0.3,
        polarisation_points: 17,
        control_points: points,
        s_max: 3.0,
        end_tolerance: 0.02,
    };
    let kappa = st.s_max * 12.6 * b.capacity_as / d.lhv_j_per_kg / (2.0 * st.end_tolerance);
    let all = start_stop_totals(net, soc0, points, kappa);
    let best = all
        .iter()
        .copied()
        .fold((f64::INFINITY, 0), |a, o| if o.0 < a.0 { o } else { a });
    assert!(best.1 > 0, "the premise: the best run stops {best:?}");
    let dp = solve_dp_polarised(net, soc0, &st, &emsopt_core::progress::Silent).unwrap();
    let r = simulate_single(net, &mut dp.policy(), soc0, false).unwrap();
    let total = r.totals.fuel_kg + kappa * r.delta_soc().powi(2);
    assert!(
        total >= best.0 - 1e-12 * best.0,
        "DP {total} below the brute force {best:?}"
    );
    assert!(
        total <= best.0 * (1.0 + 2e-4),
        "DP {total} vs brute force {best:?}"
    );
    assert_eq!(r.start_stop.unwrap().stops, best.1);
}

/// A case-2 run split at any step and continued from the first part's end state
/// (`DualRun::end`, what OPTI2 chains its pieces with) is the whole run: the same steps bit
/// for bit and the same start-stop books, also where the split falls inside a stop or after
/// the restart, so the end state carries whether the engine is stopped and has cranked.
#[test]
fn a_dual_run_continued_from_its_end_state_is_the_whole_run() {
    use emsopt_core::case2::dual::Dual;
    use emsopt_core::case2::simulate::{simulate_dual, simulate_dual_range, DualState};
    use emsopt_core::supercap::{Dcdc, Supercap};
    let speeds = [20.0, 0.0, 0.0, 0.0, 0.0, 0.0, 10.0];
    let t: Vec<f64> = (0..speeds.len()).map(|i| i as f64).collect();
    let v: Vec<f64> = speeds.iter().map(|s| s / 3.6).collect();
    let c = Cycle::new("toy", t, v, None, None, MAX_GEAR).unwrap();
    let mut d = Drive::new(
        &powertrain(),
        &c,
        &LoadProfile::Constant(40.0),
        &LoadProfile::Constant(10.0),
    )
    .unwrap();
    d.start_stop = Some(toy_start_stop());
    let n = d.len();
    let b = roomy_battery(0.5);
    let sc = Supercap {
        capacitance_f: 200.0,
        ..Supercap::default()
    };
    let dc = Dcdc::default();
    let net = Dual {
        drive: &d,
        battery: &b,
        supercap: &sc,
        dcdc: &dc,
    };
    let (soc0, u0) = (0.5, 14.8);
    // Off at steps 2 and 3, a restart at 4: one stop.
    let mut modes = vec![EngineMode::Running; n];
    modes[2] = EngineMode::Off;
    modes[3] = EngineMode::Off;
    modes[4] = EngineMode::Crank;
    let idx = vec![(1, 0); n];
    let ctl = || ReplayModes2 {
        idx: &idx,
        modes: &modes,
        points: (2, 2),
    };
    let whole = simulate_dual(net, &mut ctl(), soc0, u0, true).unwrap();
    let books = whole.start_stop.unwrap();
    assert_eq!(books.stops, 1);
    let steps = whole.history.as_ref().unwrap();
    for m in 1..n {
        let a = simulate_dual_range(net, &mut ctl(), 0..m, DualState::at(soc0, u0), true).unwrap();
        let z = simulate_dual_range(net, &mut ctl(), m..n, a.end, true).unwrap();
        let joined: Vec<_> = a
            .history
            .iter()
            .chain(z.history.iter())
            .flatten()
            .copied()
            .collect();
        assert_eq!(&joined, steps, "split at step {m}");
        assert_eq!(z.end, whole.end, "split at step {m}");
        let (x, y) = (a.start_stop.unwrap(), z.start_stop.unwrap());
        assert_eq!(x.stops + y.stops, books.stops, "split at step {m}: stops");
        assert_eq!(
            x.engine_off_s + y.engine_off_s,
            books.engine_off_s,
            "split at step {m}"
        );
        assert_eq!(
            x.cranking_j + y.cranking_j,
            books.cranking_j,
            "split at step {m}"
        );
    }
}
