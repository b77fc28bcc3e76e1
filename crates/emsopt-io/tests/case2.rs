//! Case study 2 on the bundled default scenario: the dual-storage books close, limits hold,
//! the co-state dynamics match a finite difference, RT2 is causal.

use emsopt_core::case2::dual::Dual;
use emsopt_core::case2::hamiltonian_dual;
use emsopt_core::case2::simulate::{simulate_dual, DualRun};
use emsopt_core::case2::{Bl2, Rt2};
use emsopt_core::hamiltonian::Costates;
use emsopt_io::scenario::{Scenario, Setup};
use std::path::Path;

fn setup() -> Setup {
    Scenario::default()
        .build("default", Path::new("."))
        .unwrap()
}

fn net(s: &Setup) -> Dual<'_> {
    Dual {
        drive: &s.drive,
        battery: &s.battery,
        supercap: &s.scenario.supercap,
        dcdc: &s.scenario.dcdc,
    }
}

fn check(s: &Setup, r: &DualRun) {
    let t = &r.totals;
    assert!(
        t.balance_residual_j().abs() < 1e-9 * t.fuel_j,
        "residual {}",
        t.balance_residual_j()
    );
    // Supercapacitor energy: the books (mid-step voltage) equal the change of ½·C·U_c²
    // to rounding, with no integration residue.
    let sc = &s.scenario.supercap;
    let h = r.history.as_ref().unwrap();
    let exact = sc.energy_j(r.u_c_end) - sc.energy_j(r.u_c_start);
    let moved: f64 = h
        .iter()
        .zip(&s.drive.steps)
        .map(|(rec, st)| (rec.flows.i_sc * st.dt_s).abs() * rec.u_c)
        .sum();
    assert!(
        (t.supercap_j - exact).abs() < 1e-12 * moved,
        "{} vs {} (energy moved {moved} J)",
        t.supercap_j,
        exact
    );
    assert!(t.supercap_dcdc_loss_j > 0.0);
    let dc = &s.scenario.dcdc;
    for (rec, st) in h.iter().zip(&s.drive.steps) {
        let f = &rec.flows;
        assert!(
            rec.u_c >= sc.hard_min_v - 1e-9 && rec.u_c <= sc.hard_max_v + 1e-9,
            "t {}: U_c {}",
            st.time_s,
            rec.u_c
        );
        assert!(f.i_dc_out >= 0.0 && f.i_dc_out <= dc.current_max_a + 1e-9);
        // Above the battery: U_c after the step by the margin over this step's bus voltage.
        assert!(
            f.u_c_next >= f.u_bat + sc.battery_margin_v - 1e-9,
            "t {}: U_c {} V, U_bat {} V",
            st.time_s,
            f.u_c_next,
            f.u_bat
        );
        assert!(rec.u_c >= f.u_bat, "t {}", st.time_s);
        let accept = s.battery.at(rec.soc).charge_limit_a;
        assert!(
            -f.i_bat <= accept + 1e-9,
            "t {}: charge {} A",
            st.time_s,
            -f.i_bat
        );
        assert!(f.i_alt >= 0.0 && f.i_alt <= st.i_alt_max + 1e-9);
        assert!(f.t_ice <= st.t_ice_max + 1e-6);
        // Each bus balances with its loads drawn at its voltage.
        let esc = st.i_esc + st.p_esc_w / f.u_sc;
        assert!(
            (f.i_sc - (esc - f.i_dc_out)).abs() < 1e-9,
            "t {}",
            st.time_s
        );
        let aux = st.i_aux + st.p_aux_w / f.u_bat;
        assert!(
            (f.i_bat - (aux + f.i_dc_in - f.i_alt)).abs() < 1e-9,
            "t {}",
            st.time_s
        );
        assert!(f.p_dc_out <= f.p_dc_in + 1e-12);
    }
}

#[test]
fn bl2_and_rt2_books_close_and_limits_hold() {
    let s = setup();
    let n = net(&s);
    let sc = &s.scenario;
    let (soc0, u0) = (
        sc.initial.soc_case2_pct / 100.0,
        sc.initial.supercap_voltage_v,
    );
    let bl = simulate_dual(n, &mut Bl2::new(sc.strategies.bl2), soc0, u0, true).unwrap();
    check(&s, &bl);
    let mut c = Rt2::new(
        sc.strategies.rt2,
        &n.point(0, soc0, u0),
        0.0,
        sc.strategies.grid2,
    );
    let rt = simulate_dual(n, &mut c, soc0, u0, true).unwrap();
    check(&s, &rt);
    // The shape of the paper's Table 2: RT2 below BL2 and charge sustaining on both stores
    // (its PI loop on U_c holds the supercapacitor near its start).
    assert!(rt.totals.fuel_kg < bl.totals.fuel_kg);
    assert!(rt.delta_soc().abs() < 0.005);
    assert!(rt.delta_u_c().abs() < 0.1, "{}", rt.delta_u_c());
}

#[test]
fn rt2_reserve_keeps_a_half_size_module_alive() {
    // On the plant before the regulated net (`unregulated_plant.toml`, with RT2's gains as
    // tuned for it), without the reserve term the soft loop lets a 250 F module run dry
    // before a burst on this cycle; with it RT2 refills while fuelled when U_c falls below
    // the reserve voltage and finishes the cycle.
    let sc = Scenario::parse(
        "unregulated_plant.toml",
        include_str!("../../../scenarios/assumptions/unregulated_plant.toml"),
    )
    .unwrap();
    let s = sc.build("unregulated_plant.toml", Path::new(".")).unwrap();
    let sc = &s.scenario;
    let half = emsopt_core::supercap::Supercap {
        capacitance_f: 0.5 * sc.supercap.capacitance_f,
        ..sc.supercap.clone()
    };
    let n = Dual {
        drive: &s.drive,
        battery: &s.battery,
        supercap: &half,
        dcdc: &sc.dcdc,
    };
    let (soc0, u0) = (
        sc.initial.soc_case2_pct / 100.0,
        sc.initial.supercap_voltage_v,
    );
    let run = |gains: emsopt_core::case2::Rt2Gains| {
        let mut c = Rt2::new(gains, &n.point(0, soc0, u0), 0.0, sc.strategies.grid2);
        simulate_dual(n, &mut c, soc0, u0, false)
    };
    let with = run(sc.strategies.rt2).expect("RT2 with its reserve runs 250 F");
    assert!(with.u_c_end > half.hard_min_v);
    let mut off = sc.strategies.rt2;
    off.reserve.kp = 0.0;
    assert!(
        run(off).is_err(),
        "the reserve should be what keeps 250 F alive"
    );
}

/// On the regulated bus the supercapacitor's floor is the regulator's top plus the margin
/// (15.1 V) wherever the alternator can lift the bus there, so a 250 F module holds 3.5 kJ
/// above it even from 16 V, and the eSC's 6 kJ bursts (the DC/DC adding at most 2.7 kJ)
/// drain it: RT2 stops with the limit named, the floor's voltage in the message.
#[test]
fn a_half_size_module_cannot_ride_the_bursts_above_the_regulated_floor() {
    let s = setup();
    let sc = &s.scenario;
    let half = emsopt_core::supercap::Supercap {
        capacitance_f: 0.5 * sc.supercap.capacitance_f,
        ..sc.supercap.clone()
    };
    let n = Dual {
        drive: &s.drive,
        battery: &s.battery,
        supercap: &half,
        dcdc: &sc.dcdc,
    };
    let (soc0, u0) = (
        sc.initial.soc_case2_pct / 100.0,
        sc.initial.supercap_voltage_v,
    );
    let mut c = Rt2::new(
        sc.strategies.rt2,
        &n.point(0, soc0, u0),
        0.0,
        sc.strategies.grid2,
    );
    let e = simulate_dual(n, &mut c, soc0, u0, false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("15.100 V") && e.contains("margin"), "{e}");
}

#[test]
fn co_state_dynamics_match_a_finite_difference() {
    let s = setup();
    let n = net(&s);
    let sc = &s.scenario.supercap;
    let lhv = s.drive.lhv_j_per_kg;
    let c = Costates {
        lambda1: -3.3 * 12.7 * s.battery.capacity_as,
        lambda2: -3.5 * 15.0 * sc.capacitance_f,
        lambda_d: 2e4,
    };
    let mut checked = 0;
    for k in (0..s.drive.len()).step_by(7) {
        // Above the regulated bus's floor (15.1 V), inside the band and at its top.
        for u_c in [15.3, 15.7, 15.98] {
            for u in [[0.0, 0.0], [40.0, 20.0], [90.0, 55.0]] {
                let p = n.point(k, 0.9, u_c);
                let Ok(f) = p.evaluate(u) else { continue };
                let h = |uc: f64| {
                    let q = n.point(k, 0.9, uc);
                    q.evaluate(u).ok().map(|g| {
                        hamiltonian_dual(
                            &g,
                            &c,
                            lhv,
                            s.battery.capacity_as,
                            sc.capacitance_f,
                            sc.penalty(uc),
                        )
                    })
                };
                let d = 1e-5;
                let (Some(hp), Some(hm)) = (h(u_c + d), h(u_c - d)) else {
                    continue;
                };
                let fd = (hp - hm) / (2.0 * d);
                let an = p.dh_du_c(&f, &c);
                // Kinks of the fuel map or the brake clamp between u_c ± d are skipped.
                let (hp2, hm2) = (
                    h(u_c + 2.0 * d).unwrap_or(hp),
                    h(u_c - 2.0 * d).unwrap_or(hm),
                );
                let fd2 = (hp2 - hm2) / (4.0 * d);
                if (fd - fd2).abs() > 1e-3 * fd.abs().max(1.0) {
                    continue;
                }
                assert!(
                    (fd - an).abs() <= 1e-4 * fd.abs().max(1.0),
                    "step {k}, U_c {u_c}, u {u:?}: fd {fd} vs analytic {an}"
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 200, "only {checked} points checked");
}

#[test]
fn rt2_is_causal() {
    let s = setup();
    let sc = &s.scenario;
    let (soc0, u0) = (
        sc.initial.soc_case2_pct / 100.0,
        sc.initial.supercap_voltage_v,
    );
    let run = |drive: &emsopt_core::drive::Drive| {
        let n = Dual {
            drive,
            battery: &s.battery,
            supercap: &sc.supercap,
            dcdc: &sc.dcdc,
        };
        let mut c = Rt2::new(
            sc.strategies.rt2,
            &n.point(0, soc0, u0),
            0.0,
            sc.strategies.grid2,
        );
        simulate_dual(n, &mut c, soc0, u0, true)
            .unwrap()
            .history
            .unwrap()
    };
    let base = run(&s.drive);
    let m = 500;
    let mut cycle = s.cycle.clone();
    for v in cycle.speed_mps[m..].iter_mut() {
        *v *= 0.8;
    }
    let esc = emsopt_core::drive::LoadProfile::Generator(sc.loads.esc.generator.generator());
    let aux = emsopt_core::drive::LoadProfile::ConstantPower(sc.loads.aux.power_w.unwrap());
    let changed = emsopt_core::drive::Drive::new(&s.powertrain, &cycle, &aux, &esc).unwrap();
    let other = run(&changed);
    for k in 0..m - 1 {
        assert_eq!(base[k].decision, other[k].decision, "step {k}");
    }
    assert!((m..base.len()).any(|k| base[k].decision != other[k].decision));
}

#[test]
fn dp2_books_close_limits_hold_and_it_bounds_rt2() {
    use emsopt_core::case2::dp::{solve_dp2, Dp2Settings};
    let s = setup();
    let n = net(&s);
    let sc = &s.scenario;
    let (soc0, u0) = (
        sc.initial.soc_case2_pct / 100.0,
        sc.initial.supercap_voltage_v,
    );
    // A coarse grid keeps the debug-build test short; its grid error is a few tenths of a
    // percent (docs/model.md), so the bound on RT2 is loose.
    let st = Dp2Settings {
        soc_points: 11,
        u_c_points: 15,
        alt_points: 11,
        dc_points: 6,
        ..sc.strategies.dp2.settings()
    };
    let dp = solve_dp2(n, soc0, u0, &st).unwrap();
    let r = simulate_dual(n, &mut dp.policy(), soc0, u0, true).unwrap();
    check(&s, &r);
    let mut c = Rt2::new(
        sc.strategies.rt2,
        &n.point(0, soc0, u0),
        0.0,
        sc.strategies.grid2,
    );
    let rt = simulate_dual(n, &mut c, soc0, u0, false).unwrap();
    let lhv = s.drive.lhv_j_per_kg;
    let (a, b) = (
        r.totals.corrected_fuel_kg(3.34, lhv),
        rt.totals.corrected_fuel_kg(3.34, lhv),
    );
    assert!(a <= b * 1.01, "DP2 {a} vs RT2 {b}");
}

#[test]
fn opti2_converges_on_a_short_cycle_and_beats_the_baseline() {
    use emsopt_core::case2::opti::solve_opti2;
    let s = setup();
    let sc = &s.scenario;
    // The first 240 s of the Artemis Rural Road, with its first eSC bursts.
    let mut cycle = s.cycle.clone();
    cycle.time_s.truncate(241);
    cycle.speed_mps.truncate(241);
    let aux = emsopt_core::drive::LoadProfile::ConstantPower(sc.loads.aux.power_w.unwrap());
    let esc = emsopt_core::drive::LoadProfile::Generator(sc.loads.esc.generator.generator());
    let drive = emsopt_core::drive::Drive::new(&s.powertrain, &cycle, &aux, &esc).unwrap();
    assert!(drive.steps.iter().any(|st| st.p_esc_w > 0.0));
    let n = Dual {
        drive: &drive,
        battery: &s.battery,
        supercap: &sc.supercap,
        dcdc: &sc.dcdc,
    };
    let (soc0, u0) = (
        sc.initial.soc_case2_pct / 100.0,
        sc.initial.supercap_voltage_v,
    );
    let st = sc.opti2_settings();
    let o = solve_opti2(n, soc0, u0, &st).unwrap();
    assert!(
        o.converged,
        "ΔSOC {} ΔU_c {}",
        o.run.delta_soc(),
        o.run.delta_u_c()
    );
    assert!(
        o.run.delta_soc().abs() <= st.battery.tolerance
            && o.run.delta_u_c().abs() <= st.supercap.tolerance
    );
    let bl = simulate_dual(n, &mut Bl2::new(sc.strategies.bl2), soc0, u0, false).unwrap();
    let lhv = drive.lhv_j_per_kg;
    let price = o.s.0;
    assert!(o.run.totals.corrected_fuel_kg(price, lhv) < bl.totals.corrected_fuel_kg(price, lhv));
    assert!(o.run.totals.balance_residual_j().abs() < 1e-9 * o.run.totals.fuel_j);
}

#[test]
fn opti2_aimed_and_bracketed_reach_the_same_optimum() {
    use emsopt_core::case2::opti::solve_opti2;
    let s = setup();
    let sc = &s.scenario;
    // The first 480 s of the Artemis Rural Road: bursts enough for the plan to split.
    let mut cycle = s.cycle.clone();
    cycle.time_s.truncate(481);
    cycle.speed_mps.truncate(481);
    let aux = emsopt_core::drive::LoadProfile::ConstantPower(sc.loads.aux.power_w.unwrap());
    let esc = emsopt_core::drive::LoadProfile::Generator(sc.loads.esc.generator.generator());
    let drive = emsopt_core::drive::Drive::new(&s.powertrain, &cycle, &aux, &esc).unwrap();
    let n = Dual {
        drive: &drive,
        battery: &s.battery,
        supercap: &sc.supercap,
        dcdc: &sc.dcdc,
    };
    let (soc0, u0) = (
        sc.initial.soc_case2_pct / 100.0,
        sc.initial.supercap_voltage_v,
    );
    let bracketed = sc.opti2_settings();
    assert!(!bracketed.aim, "bracketed is the default");
    let aimed = emsopt_core::case2::opti::Opti2Settings {
        aim: true,
        ..bracketed
    };
    let a = solve_opti2(n, soc0, u0, &aimed).unwrap();
    let b = solve_opti2(n, soc0, u0, &bracketed).unwrap();
    // Both end within the SOC tolerance; on this stretch U_c(T) jumps over its target with
    // s2 by 0.016 V (the DC/DC grid's discreteness: a step switches its current as a whole),
    // so both report the jump's side, the same one.
    for o in [&a, &b] {
        assert!(
            o.run.delta_soc().abs() <= bracketed.battery.tolerance,
            "{}",
            o.run.delta_soc()
        );
        assert!(
            o.run.delta_u_c().abs() <= 0.02,
            "ΔU_c {}",
            o.run.delta_u_c()
        );
    }
    assert_eq!(a.converged, b.converged);
    // Both end within the tolerances, so they differ by at most what those are worth: the
    // corrected fuel at one price takes the stored energy's difference out, and what is
    // left is the step-wise choices' discreteness, well below 1e-5.
    let lhv = drive.lhv_j_per_kg;
    let price = b.s.0;
    let (fa, fb) = (
        a.run.totals.corrected_fuel_kg(price, lhv),
        b.run.totals.corrected_fuel_kg(price, lhv),
    );
    // On the polarising battery the correction at one price leaves the branches' state out,
    // and the two land 6.9e-5 apart on this stretch: within what the SOC tolerance is worth
    // (0.01 % SOC of 70 Ah at s ≈ 4: 0.03 g, 1e-4 of the fuel).
    assert!(
        (fa - fb).abs() <= 1e-4 * fb,
        "aimed {fa} kg, bracketed {fb} kg"
    );
    assert!((a.s.0 - b.s.0).abs() <= 0.01, "s1 {} vs {}", a.s.0, b.s.0);
}

#[test]
fn a_partly_given_rt2_term_keeps_its_other_tuned_gain() {
    let sc = emsopt_io::scenario::Scenario::parse(
        "t.toml",
        "[strategies.rt2.ceiling]\nkp = 50.0\n[strategies.rt2.reserve]\nkp = 20.0\n",
    )
    .unwrap();
    let tuned = emsopt_core::case2::Rt2Gains::default();
    let g = sc.strategies.rt2;
    assert_eq!(g.ceiling.kp, 50.0);
    assert_eq!(
        g.ceiling.voltage_v, tuned.ceiling.voltage_v,
        "setting the gain keeps the voltage"
    );
    assert_eq!(g.reserve.kp, 20.0);
    assert_eq!(g.reserve.voltage_v, tuned.reserve.voltage_v);
    assert!(sc.build("t.toml", Path::new(".")).is_ok());
    // The tuned terms are off (K = 0): a voltage given alone would do nothing, and is refused
    // with the gain to give.
    assert!(tuned.ceiling.kp == 0.0 && tuned.reserve.kp == 0.0);
    let alone = emsopt_io::scenario::Scenario::parse(
        "v.toml",
        "[strategies.rt2.ceiling]\nvoltage_v = 15.5\n",
    )
    .unwrap();
    let e = alone
        .build("v.toml", Path::new("."))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("strategies.rt2.ceiling.voltage_v = 15.5") && e.contains("kp"),
        "{e}"
    );
}
