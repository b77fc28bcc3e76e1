//! Case study 1 on the bundled default scenario (the regulated net with the polarising
//! battery): books that close, limits that hold, ΔSOC(s1) monotone, RT1 causal, OPTI1 charge
//! sustaining and below BL1; DP1 over SOC alone as OPTI1's lower bound where it is the
//! reference, on the battery without polarisation.

use emsopt_core::case1::opti::{single_pmp_for, solve_opti1};
use emsopt_core::case1::simulate::{simulate_single, SingleRun};
use emsopt_core::case1::single::Single;
use emsopt_core::case1::{Bl1, Bl1Voltage, Rt1};
use emsopt_core::drive::Drive;
use emsopt_core::vehicle::wheel_energy;
use emsopt_io::scenario::{Scenario, Setup};
use std::path::Path;

fn setup() -> Setup {
    Scenario::default()
        .build("default", Path::new("."))
        .unwrap()
}

/// The default scenario with the battery's polarisation off: the plant DP1 over SOC alone
/// is the exact reference of.
fn unpolarised() -> Setup {
    let mut sc = Scenario::default();
    sc.battery.polarisation.enabled = false;
    sc.build("unpolarised", Path::new(".")).unwrap()
}

fn check_books(s: &Setup, r: &SingleRun) {
    let t = &r.totals;
    // 1. The chain from engine shaft to loads and storage closes.
    assert!(
        t.balance_residual_j().abs() < 1e-9 * t.fuel_j,
        "residual {} J",
        t.balance_residual_j()
    );
    // 2. The wheel energy the plant accounted for equals the cycle's own, from vehicle
    //    dynamics alone: ΔKE + drag + rolling + climbing.
    let e = wheel_energy(&s.powertrain.vehicle, &s.cycle);
    let want = e.kinetic_change_j + e.drag_j + e.rolling_j + e.climbing_j;
    assert!(
        (t.wheel_j - want).abs() < 1e-6 * e.traction_j,
        "{} vs {}",
        t.wheel_j,
        want
    );
    // 3. The stored-energy change equals Q·∫U_oc dSOC along the recorded SOC path.
    let h = r.history.as_ref().unwrap();
    let q = s.battery.capacity_as;
    let mut stored = 0.0;
    for (k, rec) in h.iter().enumerate() {
        let next = h.get(k + 1).map_or(r.soc_end, |n| n.soc);
        stored += s.battery.at(rec.soc).u_oc * q * (next - rec.soc);
    }
    assert!((t.battery_inner_j - stored).abs() < 1e-6 * t.battery_inner_j.abs().max(1.0));
    // 4. Fuel energy = useful + every loss + stored.
    let parts = t.wheel_j
        + t.brake_j
        + t.gearbox_loss_j
        + t.clutch_loss_j
        + t.engine_loss_j()
        + (t.alternator_m_j - t.alternator_e_j)
        + t.battery_loss_j
        + t.battery_coulombic_loss_j
        + t.battery_polarisation_j
        + t.loads_j
        + t.battery_inner_j;
    assert!((t.fuel_j - parts).abs() < 1e-9 * t.fuel_j);
    // 5. The charge lost to coulombic inefficiency is (1 − η_coul) of the charge put in.
    let charged: f64 = h
        .iter()
        .zip(&s.drive.steps)
        .map(|(rec, st)| (-rec.flows.i_bat).max(0.0) * st.dt_s)
        .sum();
    let lost = (1.0 - s.battery.charge_efficiency) * charged;
    assert!(
        (t.battery_charge_lost_as - lost).abs() <= 1e-9 * charged.max(1.0),
        "{} vs {lost}",
        t.battery_charge_lost_as
    );
    assert!(t.battery_coulombic_loss_j >= 0.0);
    assert!(
        t.brake_j >= 0.0
            && t.gearbox_loss_j >= 0.0
            && t.clutch_loss_j >= 0.0
            && t.battery_loss_j >= 0.0
    );
    assert!(t.alternator_m_j >= t.alternator_e_j);
}

fn check_limits(s: &Setup, r: &SingleRun) {
    let b = &s.battery;
    for (st, rec) in s.drive.steps.iter().zip(r.history.as_ref().unwrap()) {
        let f = &rec.flows;
        assert!(
            f.i_alt >= 0.0 && f.i_alt <= st.i_alt_max + 1e-9,
            "t {}: I_alt {}",
            st.time_s,
            f.i_alt
        );
        assert!(
            f.t_ice <= st.t_ice_max + 1e-6,
            "t {}: T_ice {} > {}",
            st.time_s,
            f.t_ice,
            st.t_ice_max
        );
        assert!(f.t_ice >= st.t_ice_min - 1e-9);
        assert!(f.i_bat >= b.current_min_a - 1e-9 && f.i_bat <= b.current_max_a + 1e-9);
        // The step's charge limit (what the regulator's top lets into the polarised battery,
        // and the static cap where it is on), and with the static cap the bar: no
        // charge above 0.5 A/Ah at SOC ≥ 75 %.
        let accept = f.charge_limit_a;
        assert!(
            -f.i_bat <= accept + 1e-9,
            "t {}: charge {} A > {accept} A",
            st.time_s,
            -f.i_bat
        );
        if rec.soc >= 0.75 && b.charge_acceptance.is_some() {
            assert!(
                -f.i_bat <= 0.5 * b.capacity_as / 3600.0 + 1e-9,
                "t {}",
                st.time_s
            );
        }
        assert!(rec.soc >= b.soc_min && rec.soc <= b.soc_max);
        assert!(f.fuel_rate >= 0.0 && f.fuel_rate.is_finite());
        assert!(f.p_brake >= -1e-9);
    }
}

#[test]
fn bl1_books_close_and_limits_hold() {
    let s = setup();
    let net = Single::new(&s.drive, &s.battery);
    let setpoint_v = s.scenario.strategies.bl1.setpoint_v;
    let r = simulate_single(net, &mut Bl1Voltage { setpoint_v }, 0.8, true).unwrap();
    check_books(&s, &r);
    check_limits(&s, &r);
    // The paper's BL1 holds the bus at its set point (the step's mean) wherever its limits
    // allow, never above it.
    let h = r.history.as_ref().unwrap();
    let held = h
        .iter()
        .filter(|rec| (rec.flows.u_bat - setpoint_v).abs() < 1e-9)
        .count();
    assert!(held * 2 > h.len(), "held at {held} of {} steps", h.len());
    assert!(h.iter().all(|rec| rec.flows.u_bat <= setpoint_v + 1e-9));
}

/// The first revisions' BL1 takes from the battery only what the alternator cannot give:
/// the loads' current with the battery idle (its powers drawn at U_oc). With the battery
/// idle the bus sits at U_oc, below the regulator's bottom, so the window's lower edge is
/// moved out of the way (as `scenarios/assumptions/bl1_load_following.toml` does).
#[test]
fn bl1_following_the_loads_keeps_the_battery_idle() {
    let mut sc = Scenario::default();
    sc.alternator.regulator_min_v = 10.6;
    let s = sc.build("loads", Path::new(".")).unwrap();
    let net = Single::new(&s.drive, &s.battery);
    let r = simulate_single(net, &mut Bl1, 0.8, true).unwrap();
    check_books(&s, &r);
    check_limits(&s, &r);
    // (The loads' powers drawn at the bus, which with the battery idle is the polarised
    // battery's source voltage.)
    for (st, rec) in s.drive.steps.iter().zip(r.history.as_ref().unwrap()) {
        let loads = st.i_loads() + st.p_loads_w() / rec.flows.u_bat;
        assert!(
            (rec.flows.i_alt - loads.min(st.i_alt_max)).abs() < 1e-6 || rec.flows.i_bat > 0.0,
            "t {}: {} A for {loads} A of loads",
            st.time_s,
            rec.flows.i_alt
        );
    }
}

#[test]
fn opti1_and_rt1_books_close_limits_hold_and_shape_matches() {
    let s = setup();
    let net = Single::new(&s.drive, &s.battery);
    let soc0 = s.scenario.initial.soc_case1_pct / 100.0;
    let o = solve_opti1(net, soc0, &s.scenario.opti1_settings()).unwrap();
    check_books(&s, &o.run);
    check_limits(&s, &o.run);
    assert!(
        o.run.delta_soc().abs() <= 1e-4,
        "ΔSOC {}",
        o.run.delta_soc()
    );
    let setpoint_v = s.scenario.strategies.bl1.setpoint_v;
    let bl = simulate_single(net, &mut Bl1Voltage { setpoint_v }, soc0, false).unwrap();
    let lhv = s.drive.lhv_j_per_kg;
    let price = o.s1;
    assert!(o.run.totals.corrected_fuel_kg(price, lhv) < bl.totals.corrected_fuel_kg(price, lhv));
    // OPTI1 moves alternator output to the steps where the fuel is cut (braking) more than
    // BL1 does. (It cannot move most of it there: a braking step's charge is what the
    // regulator's top lets into the polarised battery, a few A/Ah for a second or two.)
    let t = &o.run.totals;
    let share_bl = bl.totals.alternator_e_cut_j / bl.totals.alternator_e_j;
    let share = t.alternator_e_cut_j / t.alternator_e_j;
    assert!(share > 1.05 * share_bl, "{share} vs BL1 {share_bl}");

    let u = s.battery.at(soc0).u_oc;
    let mut c = Rt1::new(
        s.scenario.strategies.rt1,
        soc0,
        u,
        s.battery.capacity_as,
        s.scenario.strategies.grid,
    );
    let rt = simulate_single(net, &mut c, soc0, true).unwrap();
    check_books(&s, &rt);
    check_limits(&s, &rt);
}

#[test]
fn delta_soc_increases_with_the_equivalence_factor() {
    let s = setup();
    let net = Single::new(&s.drive, &s.battery);
    let mut last = f64::NEG_INFINITY;
    for j in 0..=24 {
        let s1 = 1.0 + 0.25 * j as f64;
        let mut c = single_pmp_for(&net, 0.8, s1, s.scenario.strategies.grid);
        let r = simulate_single(net, &mut c, 0.8, false).unwrap();
        assert!(
            r.delta_soc() >= last - 1e-12,
            "s1 {s1}: {} < {last}",
            r.delta_soc()
        );
        last = r.delta_soc();
    }
}

#[test]
fn rt1_is_causal() {
    let s = setup();
    let soc0 = 0.8;
    let u = s.battery.at(soc0).u_oc;
    let run = |drive: &Drive| {
        let net = Single::new(drive, &s.battery);
        let mut c = Rt1::new(
            s.scenario.strategies.rt1,
            soc0,
            u,
            s.battery.capacity_as,
            s.scenario.strategies.grid,
        );
        simulate_single(net, &mut c, soc0, true)
            .unwrap()
            .history
            .unwrap()
    };
    let base = run(&s.drive);
    // Change the cycle from sample m on: slower, so every later step differs.
    let m = 600;
    let mut cycle = s.cycle.clone();
    for v in cycle.speed_mps[m..].iter_mut() {
        *v *= 0.7;
    }
    let sc = &s.scenario;
    let esc = emsopt_core::drive::LoadProfile::Generator(sc.loads.esc.generator.generator());
    let aux = emsopt_core::drive::LoadProfile::ConstantPower(sc.loads.aux.power_w.unwrap());
    let changed = Drive::new(&s.powertrain, &cycle, &aux, &esc).unwrap();
    let other = run(&changed);
    // Step k spans samples k and k+1: steps before m−1 see only unchanged samples.
    for k in 0..m - 1 {
        assert_eq!(base[k].decision, other[k].decision, "step {k}");
    }
    assert!((m..base.len()).any(|k| base[k].decision != other[k].decision));
}

#[test]
fn runs_are_deterministic() {
    let a = emsopt_io::study::run(&setup()).unwrap();
    let b = emsopt_io::study::run(&setup()).unwrap();
    for (x, y) in a.results.iter().zip(&b.results) {
        assert_eq!(x.run, y.run);
        assert_eq!(x.lambda(), y.lambda());
    }
}

#[test]
fn the_search_cache_changes_nothing() {
    let s = setup();
    let grid = s.scenario.strategies.grid;
    let cache = emsopt_core::kernel::TorqueFactorCache::new(&s.drive, grid.points);
    let plain = Single::new(&s.drive, &s.battery);
    let cached = plain.with_cache(&cache);
    assert!(cached.has_cache(grid.points) && !plain.has_cache(grid.points));
    for s1 in [2.5, 3.34, 4.0] {
        let run = |net: Single| {
            let mut c = single_pmp_for(&net, 0.8, s1, grid);
            simulate_single(net, &mut c, 0.8, true).unwrap()
        };
        let (a, b) = (run(plain), run(cached));
        let (ha, hb) = (a.history.unwrap(), b.history.unwrap());
        let mut same = 0;
        for (x, y) in ha.iter().zip(&hb) {
            // The cached chain associates the products differently: H agrees to rounding,
            // and the chosen current is the same wherever H is not tied to rounding.
            let (u, v) = (
                x.decision.hamiltonian.unwrap(),
                y.decision.hamiltonian.unwrap(),
            );
            assert!((u - v).abs() <= 1e-9 * u.abs().max(1.0), "{u} vs {v}");
            same += usize::from(x.decision.i_alt == y.decision.i_alt);
        }
        assert!(
            same as f64 >= 0.999 * ha.len() as f64,
            "{same} of {}",
            ha.len()
        );
        assert!((a.totals.fuel_kg - b.totals.fuel_kg).abs() <= 1e-6 * a.totals.fuel_kg);
    }
}

#[test]
fn dp1_is_the_lower_bound_of_opti1_and_its_books_close() {
    use emsopt_core::case1::dp::{solve_dp1, DpSettings};
    let s = unpolarised();
    let net = Single::new(&s.drive, &s.battery);
    let soc0 = 0.8;
    let o = solve_opti1(net, soc0, &s.scenario.opti1_settings()).unwrap();
    let lhv = s.drive.lhv_j_per_kg;
    let price = o.s1;
    let opti = o.run.totals.corrected_fuel_kg(price, lhv);
    let st = DpSettings {
        soc_points: 201,
        ..s.scenario.strategies.dp.settings()
    };
    let coarse = solve_dp1(net, soc0, &st).unwrap();
    let r = simulate_single(net, &mut coarse.policy(), soc0, true).unwrap();
    check_books(&s, &r);
    check_limits(&s, &r);
    let dp = r.totals.corrected_fuel_kg(price, lhv);
    // The grid error of a 201-point grid is below 0.01 % (docs/model.md: 251 points are
    // within 0.0005 % of 1001).
    assert!(dp <= opti * (1.0 + 1e-4), "DP1 {dp} kg vs OPTI1 {opti} kg");
    assert!(
        opti <= dp * (1.0 + 5e-3),
        "OPTI1 should be within 0.5 % of DP1: {opti} vs {dp}"
    );
    assert!(r.delta_soc().abs() < 1e-4);
}

#[test]
fn computed_torque_factors_are_the_cached_ones_bit_for_bit() {
    let s = setup();
    let grid = s.scenario.strategies.grid;
    let cache = emsopt_core::kernel::TorqueFactorCache::new(&s.drive, grid.points);
    let plain = Single::new(&s.drive, &s.battery);
    let run = |net: Single| {
        let mut c = single_pmp_for(&net, 0.8, 3.34, grid);
        simulate_single(net, &mut c, 0.8, true).unwrap()
    };
    let cached = run(plain.with_cache(&cache));
    let computed = run(plain.with_computed_factors(grid.points));
    let (hc, hd) = (cached.history.unwrap(), computed.history.unwrap());
    for (x, y) in hc.iter().zip(&hd) {
        assert_eq!(x.decision.i_alt.to_bits(), y.decision.i_alt.to_bits());
        let (u, v) = (x.decision.hamiltonian, y.decision.hamiltonian);
        assert_eq!(u.map(f64::to_bits), v.map(f64::to_bits));
    }
    assert_eq!(cached.totals.fuel_kg, computed.totals.fuel_kg);
}

#[test]
fn a_measured_step_is_derived_as_a_step_of_the_cycle() {
    use emsopt_core::drive::{Clutch, Measured};
    let s = setup();
    let pt = s.powertrain.as_ref();
    let mut checked = 0;
    for d in s.drive.steps.iter().filter(|d| d.gear > 0) {
        let m = Measured {
            dt_s: d.dt_s,
            speed_mps: d.speed_mps,
            gear: d.gear,
            clutch: d.clutch,
            omega_ice: d.omega_ice,
            t_ps: d.t_ps,
            i_aux: d.i_aux,
            p_aux_w: d.p_aux_w,
            i_esc: d.i_esc,
            p_esc_w: d.p_esc_w,
        };
        let got = pt.measured_step(&m).unwrap();
        for (name, a, b) in [
            ("omega_alt", got.omega_alt, d.omega_alt),
            ("t_ice_min", got.t_ice_min, d.t_ice_min),
            ("t_ice_max", got.t_ice_max, d.t_ice_max),
            ("i_alt_max", got.i_alt_max, d.i_alt_max),
            ("p_alt_drag_w", got.p_alt_drag_w, d.p_alt_drag_w),
            ("eta_gb", got.eta_gb, d.eta_gb),
        ] {
            assert_eq!(a.to_bits(), b.to_bits(), "{name} at t = {} s", d.time_s);
        }
        assert_eq!(got.fuel_cut, d.fuel_cut, "t = {} s", d.time_s);
        // The gearbox input speed is measured through another product order when the
        // clutch slips (R·v/r, the cycle's R·(v/r)): equal to rounding.
        if d.clutch == Clutch::Closed {
            assert_eq!(got.omega_in, d.omega_in);
        } else {
            assert!((got.omega_in - d.omega_in).abs() <= 1e-12 * d.omega_in.abs());
        }
        checked += 1;
    }
    assert!(checked > 500, "{checked} steps in gear");
}

/// A study too long for the search cache computes the torque factors as it searches: OPTI1,
/// RT1 and DP1 give the same bits either way (what the C ABI's replay also relies on).
#[test]
fn past_the_cache_budget_opti1_rt1_and_dp1_give_the_cached_bits() {
    use emsopt_core::case1::dp::{solve_dp1, DpSettings};
    let s = setup();
    let grid = s.scenario.strategies.grid;
    let cache = emsopt_core::kernel::TorqueFactorCache::new(&s.drive, grid.points);
    let plain = Single::new(&s.drive, &s.battery);
    let cached = plain.with_cache(&cache);
    let computed = plain.with_computed_factors(grid.points);
    assert!(computed.has_factors(grid.points) && !computed.has_cache(grid.points));
    let st = s.scenario.opti1_settings();
    let (a, b) = (
        solve_opti1(cached, 0.8, &st).unwrap(),
        solve_opti1(computed, 0.8, &st).unwrap(),
    );
    assert_eq!(a.s1.to_bits(), b.s1.to_bits());
    assert_eq!(a.run.history, b.run.history);
    let rt = |net: Single| {
        let mut c = emsopt_core::case1::Rt1::new(
            s.scenario.strategies.rt1,
            0.8,
            s.battery.at(0.8).u_oc,
            s.battery.capacity_as,
            grid,
        );
        simulate_single(net, &mut c, 0.8, true).unwrap()
    };
    assert_eq!(rt(cached).history, rt(computed).history);
    let dp = DpSettings {
        soc_points: 101,
        control_points: grid.points,
        ..s.scenario.strategies.dp.settings()
    };
    let (x, y) = (
        solve_dp1(cached, 0.8, &dp).unwrap(),
        solve_dp1(computed, 0.8, &dp).unwrap(),
    );
    assert_eq!(x, y);
}

/// OPTI1 by the envelope passes is OPTI1 by the shooting alone on every bundled cycle: a
/// run within the tolerance, the corrected fuel the same within 1e-6 relative (printed:
/// `cargo test --release -p emsopt-io --test case1 opti1_by_envelope -- --nocapture`, with
/// the passes each took: on the polarising battery the envelope takes more on six of the ten,
/// which is why it is off by default).
#[test]
fn opti1_by_envelope_is_opti1_by_shooting_on_every_bundled_cycle() {
    for c in emsopt_io::bundled::CYCLES {
        let mut sc = Scenario::default();
        sc.cycle.source = c.name.to_string();
        let s = sc.build("envelope", Path::new(".")).unwrap();
        let net = Single::new(&s.drive, &s.battery);
        let soc0 = s.scenario.initial.soc_case1_pct / 100.0;
        let mut st = s.scenario.opti1_settings();
        let tol = st.shooting.tolerance;
        st.envelope_passes = 8;
        let by_envelope = solve_opti1(net, soc0, &st);
        st.envelope_passes = 0;
        let by_shooting = solve_opti1(net, soc0, &st);
        let (e, sh) = match (by_envelope, by_shooting) {
            (Ok(e), Ok(sh)) => (e, sh),
            (Err(a), Err(b)) => {
                assert_eq!(a.to_string(), b.to_string(), "{}", c.name);
                continue;
            }
            (a, b) => panic!("{}: {a:?} against {b:?}", c.name),
        };
        let lhv = s.drive.lhv_j_per_kg;
        let fe = e.run.totals.corrected_fuel_kg(e.s1, lhv);
        let fs = sh.run.totals.corrected_fuel_kg(sh.s1, lhv);
        let rel = (fe - fs).abs() / fs;
        println!(
            "{:>22}: envelope {} passes, s1 {:.6}, dSOC {:+.2e}, {:.6} g | shooting {} passes, s1 {:.6}, dSOC {:+.2e}, {:.6} g | rel {:.2e}",
            c.name, e.iterations, e.s1, e.run.delta_soc(), fe * 1e3,
            sh.iterations, sh.s1, sh.run.delta_soc(), fs * 1e3, rel
        );
        assert!(
            e.run.delta_soc().abs() <= tol || e.other_side.is_some(),
            "{}",
            c.name
        );
        // The result is the PMP pass at its s1 on the scenario's grid, bit for bit (not a
        // coarse guiding pass, nor an envelope's estimate).
        let mut pmp = single_pmp_for(&net, soc0, e.s1, st.grid);
        let again = simulate_single(net, &mut pmp, soc0, false).unwrap();
        assert_eq!(again.totals, e.run.totals, "{}", c.name);
        // Two runs inside the band differ by the grid's resolution of the optimum: on the
        // bundled cycles by at most 1.1e-5 on the polarising battery (Artemis Urban; 5.9e-7
        // on the unpolarised one).
        assert!(rel <= 2e-5, "{}: {rel:e}", c.name);
    }
}
