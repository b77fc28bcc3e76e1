//! What the polarisation costs as a state, on the default plant (the regulated 14 V net with
//! the polarising battery) over the whole Artemis Rural Road: DP1 over SOC alone (its
//! backward pass relaxes the polarisation at each step's start, its forward pass runs on the
//! real state) against DP1 over SOC × both branches' voltages (`dp_polarised`, what
//! `emsopt run` runs as DP1 on a polarising battery) at growing grids, to show that DP's own
//! grid error, and OPTI1, whose Hamiltonian neglects the polarisation's co-state. All are
//! corrected at OPTI1's price.
//!
//! Then case study 2 on the first 240 s: OPTI2, DP2 over SOC × U_c alone and DP2 over
//! SOC × U_c × both branches (a 4-D grid, too slow for the whole cycle).
//!
//! Run: `cargo run --release -p emsopt-io --example dp_polarisation` (`-- case2` for the
//! second part alone)

use emsopt_core::case1::dp_polarised::{solve_dp_polarised, DpPolarisedSettings};
use emsopt_core::case1::simulate::simulate_single;
use emsopt_core::case1::single::Single;
use emsopt_core::progress::Silent;
use emsopt_io::scenario::Scenario;
use std::path::Path;

fn main() {
    let sc = Scenario::default();
    let s = sc.build("default", Path::new(".")).expect("builds");
    let net = Single::new(&s.drive, &s.battery);
    let soc0 = sc.initial.soc_case1_pct / 100.0;
    let lhv = s.drive.lhv_j_per_kg;
    if std::env::args().any(|a| a == "case2") {
        case2(&sc, &s);
        return;
    }
    let opti =
        emsopt_core::case1::opti::solve_opti1(net, soc0, &sc.opti1_settings()).expect("OPTI1");
    let price = opti.s1;
    let corrected =
        |r: &emsopt_core::case1::simulate::SingleRun| r.totals.corrected_fuel_kg(price, lhv) * 1e3;
    println!(
        "| OPTI1 (U_p's co-state neglected), s1 = {price:.4} | {:.3} | {:+.3} | |",
        corrected(&opti.run),
        opti.run.delta_soc() * 100.0
    );
    let t = std::time::Instant::now();
    let dp1 =
        emsopt_core::case1::dp::solve_dp1(net, soc0, &sc.strategies.dp.settings()).expect("DP1");
    let run = simulate_single(net, &mut dp1.policy(), soc0, false).expect("DP1 runs");
    println!(
        "| DP1 over SOC alone, {} × {} (U_p relaxed in its backward pass) | {:.3} | {:+.3} | {:.1} s |",
        sc.strategies.dp.soc_points,
        sc.strategies.dp.control_points,
        corrected(&run),
        run.delta_soc() * 100.0,
        t.elapsed().as_secs_f64()
    );
    let d = sc.strategies.dp_polarised.settings();
    for (soc_points, polarisation_points, control_points) in [
        (41, 7, 31),
        (61, 9, 41),
        (d.soc_points, d.polarisation_points, d.control_points),
        (101, 13, 61),
        (121, 15, 81),
    ] {
        let st = DpPolarisedSettings {
            soc_points,
            polarisation_points,
            control_points,
            ..d
        };
        let t = std::time::Instant::now();
        let dp = solve_dp_polarised(net, soc0, &st, &Silent).expect("DP1 over the polarisation");
        let run = simulate_single(net, &mut dp.policy(), soc0, false).expect("DP1 runs");
        let [a, b] = dp.polarisation_grids();
        println!(
            "| DP1 over SOC × U_fast × U_slow, {soc_points} × {polarisation_points} × {polarisation_points}, {control_points} currents (U_fast {:.2}..{:.2} V, U_slow {:.2}..{:.2} V){} | {:.3} | {:+.3} | {:.1} s |",
            a.lo,
            a.hi,
            b.lo,
            b.hi,
            if st == d { " (default)" } else { "" },
            corrected(&run),
            run.delta_soc() * 100.0,
            t.elapsed().as_secs_f64()
        );
    }
    case2(&sc, &s);
}

/// Case study 2 on the first `STEPS2` s of the cycle: OPTI2, DP2 over SOC × U_c (the
/// polarisation relaxed in its backward pass) and DP2 over SOC × U_c × both branches at two
/// grids, each corrected with OPTI2's prices on that stretch.
const STEPS2: usize = 240;

fn case2(sc: &Scenario, full: &emsopt_io::scenario::Setup) {
    use emsopt_core::case2::dual::Dual;
    use emsopt_core::minimiser::Linspace;
    let mut s = full.clone();
    s.cycle.time_s.truncate(STEPS2 + 1);
    s.cycle.speed_mps.truncate(STEPS2 + 1);
    let loads = &sc.loads;
    let aux = emsopt_core::drive::LoadProfile::ConstantPower(loads.aux.power_w.unwrap());
    let esc = emsopt_core::drive::LoadProfile::Generator(loads.esc.generator.generator());
    s.drive = emsopt_core::drive::Drive::new(&s.powertrain, &s.cycle, &aux, &esc).unwrap();
    let bursts = s.drive.steps.iter().filter(|x| x.p_esc_w > 0.0).count();
    let net = Dual {
        drive: &s.drive,
        battery: &s.battery,
        supercap: &sc.supercap,
        dcdc: &sc.dcdc,
    };
    let (soc0, u0) = (
        sc.initial.soc_case2_pct / 100.0,
        sc.initial.supercap_voltage_v,
    );
    let lhv = s.drive.lhv_j_per_kg;
    let o =
        emsopt_core::case2::opti::solve_opti2(net, soc0, u0, &sc.opti2_settings()).expect("OPTI2");
    let (s1, s2) = (
        o.s.0,
        if o.s2_end.is_finite() {
            o.s2_end
        } else {
            o.s.0
        },
    );
    let corrected = |r: &emsopt_core::case2::simulate::DualRun| {
        r.totals.corrected_fuel_each_kg(s1, s2, lhv) * 1e3
    };
    println!();
    println!("Case study 2 on the first {STEPS2} s ({bursts} s of eSC bursts), corrected at OPTI2's s1 = {s1:.4}, s_sc = {s2:.4}:");
    println!(
        "| OPTI2 (U_p's co-state neglected) | {:.3} | {:+.3} | {:+.3} | |",
        corrected(&o.run),
        o.run.delta_soc() * 100.0,
        o.run.delta_u_c()
    );
    let st2 = emsopt_core::case2::dp::Dp2Settings {
        soc_points: 41,
        band: 0.01,
        u_c_points: 41,
        ..sc.strategies.dp2.settings()
    };
    let t = std::time::Instant::now();
    let dp2 = emsopt_core::case2::dp::solve_dp2(net, soc0, u0, &st2).expect("DP2");
    let run = emsopt_core::case2::simulate::simulate_dual(net, &mut dp2.policy(), soc0, u0, false)
        .expect("DP2 runs");
    println!(
        "| DP2 over SOC × U_c alone, 41 × 41, {} × {} currents (U_p relaxed in its backward pass) | {:.3} | {:+.3} | {:+.3} | {:.1} s |",
        st2.alt_points,
        st2.dc_points,
        corrected(&run),
        run.delta_soc() * 100.0,
        run.delta_u_c(),
        t.elapsed().as_secs_f64()
    );
    // The branches' axes: case 1's over the same stretch (the DC/DC adds its input to the
    // battery's discharge), widened by half at the discharge end.
    let single = Single::new(&s.drive, &s.battery);
    let soc_axis = Linspace::new(soc0 - 0.01, soc0 + 0.01, 3);
    let [fa, fb] = emsopt_core::case1::dp_polarised::polarisation_axes(&single, soc0, &soc_axis, 3);
    let widen = |g: Linspace| (g.lo, g.hi + 0.5 * (g.hi - g.lo).max(0.2));
    let ((a_lo, a_hi), (b_lo, b_hi)) = (widen(fa), widen(fb));
    let cap = s.battery.capacity_as;
    let u_oc = s.battery.at(soc0).u_oc;
    let k_soc = 5.0 * u_oc * cap / lhv / (2.0 * 0.005 / 100.0);
    let k_uc = 5.0 * sc.supercap.capacitance_f * u0 / lhv / (2.0 * 0.01);
    let terminal = |x: f64, u: f64| k_soc * (x - soc0).powi(2) + k_uc * (u - u0).powi(2);
    for (n_soc, n_uc, n_p, alt, dc) in [(21, 13, 6, 11, 6), (31, 19, 8, 16, 8), (41, 25, 9, 16, 8)]
    {
        let axes = [
            Linspace::new(soc0 - 0.005, soc0 + 0.005, n_soc),
            Linspace::new(
                sc.supercap.hard_min_v.max(15.0),
                sc.supercap.hard_max_v,
                n_uc,
            ),
            Linspace::new(a_lo, a_hi, n_p),
            Linspace::new(b_lo, b_hi, n_p),
        ];
        let t = std::time::Instant::now();
        let dp = dp2_polarised::Dp4::solve(net, axes, (alt, dc), terminal);
        let run = emsopt_core::case2::simulate::simulate_dual(
            net,
            &mut dp2_polarised::Policy(&dp),
            soc0,
            u0,
            false,
        )
        .expect("DP2 over the polarisation runs");
        println!(
            "| DP2 over SOC × U_c × U_fast × U_slow, {n_soc} × {n_uc} × {n_p} × {n_p}, {alt} × {dc} currents | {:.3} | {:+.3} | {:+.3} | {:.1} s |",
            corrected(&run),
            run.delta_soc() * 100.0,
            run.delta_u_c(),
            t.elapsed().as_secs_f64()
        );
    }
}

/// DP2 over SOC × U_c × both branches' voltages on a stretch of the cycle, brute along a
/// 4-D grid (multilinear cost-to-go, each candidate the plant's own `DualNet::evaluate`):
/// what DP2 over SOC × U_c alone and OPTI2 miss on a polarising battery. Too slow for the
/// whole cycle (hours), so `emsopt run` leaves DP2 out on this plant.
mod dp2_polarised {
    use emsopt_core::case1::dp_polarised::locate;
    use emsopt_core::case2::dual::Dual;
    use emsopt_core::case2::{DualController, DualDecision, DualNet};
    use emsopt_core::flows::Infeasible;
    use emsopt_core::minimiser::Linspace;
    use rayon::prelude::*;

    const INFEASIBLE_KG: f64 = emsopt_core::dp_layers::INFEASIBLE_KG;

    pub struct Dp4 {
        pub axes: [Linspace; 4],
        alt: usize,
        dc: usize,
        layers: Vec<Vec<f64>>,
    }

    impl Dp4 {
        fn index(&self, i: [usize; 4]) -> usize {
            let n = self.axes.map(|a| a.len());
            ((i[0] * n[1] + i[1]) * n[2] + i[2]) * n[3] + i[3]
        }

        fn at(&self, k: usize, x: [f64; 4]) -> f64 {
            let layer = &self.layers[k];
            let mut loc = [(0, 0.0); 4];
            let mut inside = true;
            for d in 0..4 {
                let (i, t, ok) = locate(&self.axes[d], x[d]);
                loc[d] = (i, t);
                inside &= ok;
            }
            let mut v = 0.0;
            for c in 0..16usize {
                let mut w = 1.0;
                let mut idx = [0; 4];
                for d in 0..4 {
                    let up = (c >> d) & 1;
                    idx[d] = loc[d].0 + up;
                    w *= if up == 1 { loc[d].1 } else { 1.0 - loc[d].1 };
                }
                if w != 0.0 {
                    v += w * layer[self.index(idx)];
                }
            }
            if inside {
                v
            } else {
                INFEASIBLE_KG + v
            }
        }

        fn best(&self, p: &DualNet, next: usize) -> Option<([f64; 2], f64)> {
            let (dlo, dhi) = p.dc_range().ok()?;
            let (alo, ahi) = p.alt_range();
            let dt = p.view.step.dt_s;
            let mut best: Option<([f64; 2], f64)> = None;
            for a in 0..self.alt {
                let i_alt = alo + (ahi - alo) * a as f64 / (self.alt - 1) as f64;
                for d in 0..self.dc {
                    let i_dc = dlo + (dhi - dlo) * d as f64 / (self.dc - 1) as f64;
                    let Ok(f) = p.evaluate([i_alt, i_dc]) else {
                        continue;
                    };
                    let v = f.bus.cost_rate * dt
                        + self.at(next, [f.soc_next, f.u_c_next, f.u_p_next[0], f.u_p_next[1]]);
                    if best.is_none_or(|b| v < b.1) {
                        best = Some(([i_alt, i_dc], v));
                    }
                }
            }
            best
        }

        pub fn solve(
            net: Dual,
            axes: [Linspace; 4],
            (alt, dc): (usize, usize),
            terminal: impl Fn(f64, f64) -> f64,
        ) -> Dp4 {
            let n = axes.map(|a| a.len());
            let per = n.iter().product::<usize>();
            let steps = net.len();
            let mut dp = Dp4 {
                axes,
                alt,
                dc,
                layers: vec![Vec::new(); steps + 1],
            };
            let coords = |s: usize| {
                let l = s % n[3];
                let j = (s / n[3]) % n[2];
                let c = (s / (n[3] * n[2])) % n[1];
                let i = s / (n[3] * n[2] * n[1]);
                [
                    axes[0].get(i),
                    axes[1].get(c),
                    axes[2].get(j),
                    axes[3].get(l),
                ]
            };
            dp.layers[steps] = (0..per)
                .map(|s| {
                    let x = coords(s);
                    terminal(x[0], x[1])
                })
                .collect();
            for k in (0..steps).rev() {
                let layer: Vec<f64> = (0..per)
                    .into_par_iter()
                    .map(|s| {
                        let x = coords(s);
                        let p = net.point_at(k, x[0], x[1], [x[2], x[3]]);
                        dp.best(&p, k + 1).map_or(2.0 * INFEASIBLE_KG, |b| b.1)
                    })
                    .collect();
                dp.layers[k] = layer;
            }
            dp
        }
    }

    pub struct Policy<'a>(pub &'a Dp4);

    impl DualController for Policy<'_> {
        fn decide(&mut self, p: &DualNet) -> Result<DualDecision, Infeasible> {
            match self.0.best(p, p.k + 1) {
                Some((u, v)) if v < INFEASIBLE_KG => Ok(DualDecision {
                    i_alt: u[0],
                    i_dc: u[1],
                    ..Default::default()
                }),
                _ => Err(p.dc_range().err().unwrap_or(Infeasible::Soc {
                    soc: p.soc,
                    min: self.0.axes[0].lo,
                    max: self.0.axes[0].hi,
                })),
            }
        }
    }
}
