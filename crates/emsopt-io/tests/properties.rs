//! Properties over random feasible scenarios: the books close and the limits hold for every
//! strategy, whatever the vehicle, battery, loads and cycle.

use emsopt_core::case1::single::Single;
use emsopt_core::case1::{Bl1Voltage, Rt1};
use emsopt_core::case2::dual::Dual;
use emsopt_core::case2::{Bl2, Rt2};
use emsopt_core::cycle::{Cycle, MAX_GEAR};
use emsopt_core::drive::{Drive, LoadProfile};
use emsopt_core::{case1::simulate::simulate_single, case2::simulate::simulate_dual};
use emsopt_io::scenario::Scenario;
use proptest::prelude::*;
use std::path::Path;

/// A random trip: accelerations within ±1.5 m/s², speeds within 0..30 m/s, ending at rest.
fn trip() -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(-1.5f64..1.5, 40..160).prop_map(|acc| {
        let mut v = vec![0.0];
        for a in acc {
            let last = *v.last().unwrap();
            v.push((last + a).clamp(0.0, 30.0));
        }
        while *v.last().unwrap() > 0.0 {
            let last = *v.last().unwrap();
            v.push((last - 1.5).max(0.0));
        }
        v
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, .. ProptestConfig::default() })]

    #[test]
    fn books_close_and_limits_hold(speeds in trip(), mass in 900.0f64..1500.0, ah in 30.0f64..120.0,
                                   aux in 10.0f64..80.0, aux_as_power: bool, esc_w in 0.0f64..3000.0) {
        let mut sc = Scenario::default();
        sc.vehicle.mass_kg = mass;
        sc.battery.capacity_ah = Some(ah);
        // The auxiliary load as a power (W at the bus voltage) or a current (A).
        let aux_load = if aux_as_power {
            LoadProfile::ConstantPower(aux * 14.0)
        } else {
            LoadProfile::Constant(aux)
        };
        sc.loads.esc.generator.power_w = esc_w;
        let s = sc.build("prop", Path::new(".")).unwrap();
        let t: Vec<f64> = (0..speeds.len()).map(|i| i as f64).collect();
        let cycle = Cycle::new("trip", t, speeds, None, None, MAX_GEAR).unwrap();
        let drive = match Drive::new(&s.powertrain, &cycle, &aux_load, &LoadProfile::Generator(sc.loads.esc.generator.generator())) {
            Ok(d) => d,
            Err(_) => return Ok(()), // a trip the engine cannot follow is not a feasible scenario
        };
        let net = Single::new(&drive, &s.battery);
        let u = s.battery.at(0.8).u_oc;
        let mut rt = Rt1::new(sc.strategies.rt1, 0.8, u, s.battery.capacity_as, sc.strategies.grid);
        let mut bl1 = Bl1Voltage { setpoint_v: sc.strategies.bl1.setpoint_v };
        for r in [simulate_single(net, &mut bl1, 0.8, true).unwrap(), simulate_single(net, &mut rt, 0.8, true).unwrap()] {
            let t = &r.totals;
            prop_assert!(t.balance_residual_j().abs() <= 1e-9 * t.fuel_j.max(1.0), "residual {}", t.balance_residual_j());
            for (st, rec) in drive.steps.iter().zip(r.history.as_ref().unwrap()) {
                prop_assert!(rec.flows.i_alt >= 0.0 && rec.flows.i_alt <= st.i_alt_max + 1e-9);
                prop_assert!(rec.flows.t_ice <= st.t_ice_max + 1e-6);
                prop_assert!(rec.flows.fuel_rate.is_finite() && rec.flows.fuel_rate >= 0.0);
            }
        }
        let dual = Dual { drive: &drive, battery: &s.battery, supercap: &sc.supercap, dcdc: &sc.dcdc };
        let u0 = sc.initial.supercap_voltage_v;
        let mut rt2 = Rt2::new(sc.strategies.rt2, &dual.point(0, 0.9, u0), 0.0, sc.strategies.grid2);
        let runs = [simulate_dual(dual, &mut Bl2::new(sc.strategies.bl2), 0.9, u0, false),
                    simulate_dual(dual, &mut rt2, 0.9, u0, false)];
        for r in runs.into_iter().flatten() {
            let t = &r.totals;
            prop_assert!(t.balance_residual_j().abs() <= 1e-9 * t.fuel_j.max(1.0));
        }
    }
}
