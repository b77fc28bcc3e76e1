//! Infeasible operating points are explicit outcomes that name the quantity and the values,
//! never a NaN or a silent clamp.

use emsopt_core::case1::single::Single;
use emsopt_core::case2::dual::Dual;
use emsopt_core::flows::Infeasible;
use emsopt_core::supercap::Dcdc;
use emsopt_io::scenario::Scenario;
use std::path::Path;

#[test]
fn battery_power_beyond_its_maximum() {
    let s = Scenario::default().build("d", Path::new(".")).unwrap();
    let dc = Dcdc {
        current_max_a: 5000.0,
        ..Dcdc::default()
    };
    // A huge capacitor so its voltage barely moves: the battery's power limit binds first.
    let sc = emsopt_core::supercap::Supercap {
        current_max_a: 6000.0,
        capacitance_f: 1e6,
        ..s.scenario.supercap.clone()
    };
    let net = Dual {
        drive: &s.drive,
        battery: &s.battery,
        supercap: &sc,
        dcdc: &dc,
    };
    // A step at standstill: the alternator cannot help much; ask the DC/DC for ~40 kW.
    let p = net.point(2, 0.9, 15.5);
    let e = p.evaluate([0.0, 2500.0]).unwrap_err();
    assert!(
        matches!(
            e,
            Infeasible::StoragePower { .. }
                | Infeasible::SupercapVoltage { .. }
                | Infeasible::BatteryCurrent { .. }
        ),
        "{e:?}"
    );
    // With the current limits out of the way the power limit itself shows.
    let mut b = s.battery.clone();
    b.current_max_a = 1e6;
    let net = Dual {
        drive: &s.drive,
        battery: &b,
        supercap: &sc,
        dcdc: &dc,
    };
    let p = net.point(2, 0.9, 15.5);
    match p.evaluate([0.0, 4000.0]) {
        Err(e @ Infeasible::StoragePower { p_w, max_w }) => {
            assert!(p_w > max_w && max_w.is_finite());
            assert!(e.to_string().contains("U²/(4R)"), "{e}");
        }
        other => panic!("expected StoragePower, got {other:?}"),
    }
}

#[test]
fn alternator_below_cut_in() {
    let mut sc = Scenario::default();
    sc.alternator.pulley_ratio = 1.0; // 800 rpm at idle: below the 1300 rpm cut-in
    let s = sc.build("d", Path::new(".")).unwrap();
    let net = Single::new(&s.drive, &s.battery);
    let k = s
        .drive
        .steps
        .iter()
        .position(|st| st.i_alt_max == 0.0)
        .expect("an idle step below cut-in");
    let p = net.point(k, 0.8);
    match p.evaluate(10.0) {
        Err(e @ Infeasible::AlternatorCurrent { i_a, max_a }) => {
            assert_eq!((i_a, max_a), (10.0, 0.0));
            assert!(e.to_string().contains("10.00 A outside [0, 0.00] A"), "{e}");
        }
        other => panic!("expected AlternatorCurrent, got {other:?}"),
    }
    // The strategies then leave the loads to the battery: admissible is [0, 0].
    assert_eq!(p.admissible().unwrap(), (0.0, 0.0));
}

#[test]
fn engine_above_full_load() {
    let s = Scenario::default().build("d", Path::new(".")).unwrap();
    let net = Single::new(&s.drive, &s.battery);
    let mut found = 0;
    for k in 0..s.drive.len() {
        let p = net.point(k, 0.8);
        let st = p.view.step;
        if let Err(e @ Infeasible::EngineTorque { t_nm, max_nm }) = p.evaluate(st.i_alt_max) {
            assert!(t_nm > max_nm && (max_nm - st.t_ice_max).abs() < 1e-12);
            assert!(e.to_string().contains("above full load"), "{e}");
            let (_, hi) = p.admissible().unwrap();
            assert!(hi < st.i_alt_max && p.evaluate(hi).is_ok());
            found += 1;
        }
    }
    assert!(found > 0, "the default cycle has steps near full load");
}

#[test]
fn supercapacitor_below_its_minimum() {
    let s = Scenario::default().build("d", Path::new(".")).unwrap();
    let sc = &s.scenario;
    let net = Dual {
        drive: &s.drive,
        battery: &s.battery,
        supercap: &sc.supercap,
        dcdc: &sc.dcdc,
    };
    let k = s
        .drive
        .steps
        .iter()
        .position(|st| st.p_esc_w > 1000.0)
        .expect("an eSC burst");
    // Just above the floor, a burst with the DC/DC off takes U_c below it: the floor is the
    // battery's highest voltage this step plus the margin, above the hard minimum.
    let floor = net.point(k, 0.9, 15.0).u_c_floor;
    assert!(floor > sc.supercap.hard_min_v);
    let p = net.point(k, 0.9, floor + 0.01);
    match p.evaluate([0.0, 0.0]) {
        Err(e @ Infeasible::SupercapBelowBattery { u_v, floor_v, .. }) => {
            assert!(u_v < floor_v && floor_v == floor);
            assert!(e.to_string().contains("below the battery"), "{e}");
        }
        other => panic!("expected SupercapBelowBattery, got {other:?}"),
    }
    // Above its hard maximum no DC/DC current helps, and the error says so.
    let p = net.point(k, 0.9, sc.supercap.hard_max_v + 0.5);
    match p.dc_range() {
        Err(e @ Infeasible::SupercapVoltage { u_v, max_v, .. }) => {
            assert!(u_v > max_v);
            assert!(e.to_string().contains("supercapacitor voltage"), "{e}");
        }
        other => panic!("expected SupercapVoltage, got {other:?}"),
    }
}
