//! What DP over SOC alone costs on a polarising battery (issue 38): DP1 as it runs in
//! `emsopt run` (its backward pass over SOC with the polarisation relaxed at each step's
//! start, its forward pass at the real state) against a DP that carries both polarisation
//! branches as states, over SOC × U_fast × U_slow, on the regulated net of
//! `scenarios/regulated_net.toml` (regulator top 14.5 V, where the polarisation decides how
//! much charge a step can take) over the first 400 s of the Artemis Rural Road.
//!
//! The 3-D DP evaluates the plant itself (`SingleNet::evaluate`) at every state and
//! candidate, so its only approximations are its grids: trilinear interpolation of the
//! cost-to-go and the candidate currents. It is run at two grid sizes to show its own
//! error. Both DPs end with DP1's terminal cost and are corrected at OPTI1's price.
//!
//! Run: `cargo run --release -p emsopt-io --example dp_polarisation`

use emsopt_core::case1::{SingleController, SingleDecision, SingleNet};
use emsopt_core::flows::Infeasible;
use emsopt_core::simulate::simulate_single;
use emsopt_core::single::Single;
use emsopt_io::scenario::Scenario;
use rayon::prelude::*;
use std::path::Path;

const STEPS: usize = 400;
const INFEASIBLE_KG: f64 = emsopt_core::dp::INFEASIBLE_KG;

#[derive(Clone, Copy)]
struct Axis {
    lo: f64,
    hi: f64,
    n: usize,
}

impl Axis {
    fn get(&self, i: usize) -> f64 {
        self.lo + (self.hi - self.lo) * i as f64 / (self.n - 1) as f64
    }

    /// Segment and fraction of `x`, held to the axis; `false` when outside it.
    fn locate(&self, x: f64) -> (usize, f64, bool) {
        let f = (x - self.lo) / (self.hi - self.lo) * (self.n - 1) as f64;
        let inside = (-1e-9..=(self.n - 1) as f64 + 1e-9).contains(&f);
        let f = f.clamp(0.0, (self.n - 1) as f64);
        let i = (f as usize).min(self.n - 2);
        (i, f - i as f64, inside)
    }
}

/// The cost-to-go over SOC × U_fast × U_slow, one layer per step.
struct Dp3 {
    axes: [Axis; 3],
    controls: usize,
    layers: Vec<Vec<f64>>,
}

impl Dp3 {
    fn index(&self, i: usize, j: usize, l: usize) -> usize {
        (i * self.axes[1].n + j) * self.axes[2].n + l
    }

    /// `J_k` at a state, trilinear; outside the grid the infeasible cost.
    fn at(&self, k: usize, x: [f64; 3]) -> f64 {
        let layer = &self.layers[k];
        let mut loc = [(0, 0.0); 3];
        let mut inside = true;
        for (d, a) in self.axes.iter().enumerate() {
            let (i, t, ok) = a.locate(x[d]);
            loc[d] = (i, t);
            inside &= ok;
        }
        let mut v = 0.0;
        for c in 0..8 {
            let (mut w, mut ijk) = (1.0, [0; 3]);
            for d in 0..3 {
                let up = (c >> d) & 1;
                ijk[d] = loc[d].0 + up;
                w *= if up == 1 { loc[d].1 } else { 1.0 - loc[d].1 };
            }
            if w != 0.0 {
                v += w * layer[self.index(ijk[0], ijk[1], ijk[2])];
            }
        }
        if inside {
            v
        } else {
            INFEASIBLE_KG + v
        }
    }

    /// The best control at net point `p` with its value, over `controls` even currents of
    /// the admissible interval.
    fn best(&self, p: &SingleNet, next: usize) -> Option<(f64, f64)> {
        let (lo, hi) = p.admissible().ok()?;
        let dt = p.view.step.dt_s;
        let mut best: Option<(f64, f64)> = None;
        for c in 0..self.controls {
            let u = if self.controls == 1 {
                lo
            } else {
                lo + (hi - lo) * c as f64 / (self.controls - 1) as f64
            };
            let Ok(f) = p.evaluate(u) else { continue };
            let v =
                f.bus.cost_rate * dt + self.at(next, [f.soc_next, f.u_p_next[0], f.u_p_next[1]]);
            if best.is_none_or(|b| v < b.1) {
                best = Some((u, v));
            }
        }
        best
    }

    fn solve(net: Single, axes: [Axis; 3], controls: usize, soc0: f64, kappa: f64) -> Dp3 {
        let per = axes[0].n * axes[1].n * axes[2].n;
        let n = net.len();
        let mut dp = Dp3 {
            axes,
            controls,
            layers: vec![Vec::new(); n + 1],
        };
        dp.layers[n] = (0..per)
            .map(|s| {
                let soc = axes[0].get(s / (axes[1].n * axes[2].n));
                kappa * (soc - soc0) * (soc - soc0)
            })
            .collect();
        for k in (0..n).rev() {
            let layer: Vec<f64> = (0..per)
                .into_par_iter()
                .map(|s| {
                    let l = s % axes[2].n;
                    let j = (s / axes[2].n) % axes[1].n;
                    let i = s / (axes[1].n * axes[2].n);
                    let p = net.point_at(k, axes[0].get(i), [axes[1].get(j), axes[2].get(l)]);
                    dp.best(&p, k + 1).map_or(INFEASIBLE_KG * 2.0, |b| b.1)
                })
                .collect();
            dp.layers[k] = layer;
        }
        dp
    }
}

struct Policy<'a>(&'a Dp3);

impl SingleController for Policy<'_> {
    fn decide(&mut self, p: &SingleNet) -> Result<SingleDecision, Infeasible> {
        match self.0.best(p, p.k + 1) {
            Some((u, _)) => Ok(SingleDecision {
                i_alt: u,
                ..Default::default()
            }),
            None => Err(p.admissible().err().unwrap_or(Infeasible::Soc {
                soc: p.soc,
                min: self.0.axes[0].lo,
                max: self.0.axes[0].hi,
            })),
        }
    }
}

fn main() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/regulated_net.toml");
    let text = std::fs::read_to_string(&path).expect("scenarios/regulated_net.toml");
    let sc = Scenario::parse("regulated_net.toml", &text).expect("parses");
    let mut s = sc
        .build("regulated_net.toml", Path::new("."))
        .expect("builds");
    s.cycle.time_s.truncate(STEPS + 1);
    s.cycle.speed_mps.truncate(STEPS + 1);
    let loads = &s.scenario.loads;
    let aux = emsopt_core::drive::LoadProfile::ConstantPower(loads.aux.power_w.unwrap());
    let esc = emsopt_core::drive::LoadProfile::Generator(loads.esc.generator.clone());
    s.drive = emsopt_core::drive::Drive::new(&s.powertrain, &s.cycle, &aux, &esc).unwrap();
    let net = Single::new(&s.drive, &s.battery);
    let soc0 = sc.initial.soc_case1_pct / 100.0;
    let lhv = s.drive.lhv_j_per_kg;

    let opti = emsopt_core::opti::solve_opti1(net, soc0, &sc.opti1_settings()).expect("OPTI1");
    let price = opti.s1;
    let corrected =
        |r: &emsopt_core::simulate::SingleRun| r.totals.corrected_fuel_kg(price, lhv) * 1e3;
    println!(
        "OPTI1 (co-state of U_p neglected): s1 = {price:.4}, corrected {:.4} g, ΔSOC {:+.4} %",
        corrected(&opti.run),
        opti.run.delta_soc() * 100.0
    );

    // The polarisation's range along OPTI1's run, padded: the 3-D grid's U_p axes.
    let (mut lo, mut hi) = ([0f64; 2], [0f64; 2]);
    for h in opti.run.history.iter().flatten() {
        for b in 0..2 {
            lo[b] = lo[b].min(h.flows.u_p_next[b]);
            hi[b] = hi[b].max(h.flows.u_p_next[b]);
        }
    }
    let pad = |a: f64, b: f64| (a - 0.25 * (b - a) - 0.05, b + 0.25 * (b - a) + 0.05);

    let band = 1.0;
    let dp_settings = emsopt_core::dp::DpSettings {
        band_pct: band,
        soc_points: 201,
        ..sc.strategies.dp
    };
    for soc_points in [101, 201] {
        let st = emsopt_core::dp::DpSettings {
            soc_points,
            ..dp_settings
        };
        let t = std::time::Instant::now();
        let dp1 = emsopt_core::dp::solve_dp1(net, soc0, &st).expect("DP1");
        let run = simulate_single(net, &mut dp1.policy(), soc0, false, "DP1").expect("DP1 runs");
        println!(
            "DP1 over SOC alone ({soc_points} SOC × {} currents, ±{band} %): corrected {:.4} g, ΔSOC {:+.4} %, {:.1} s",
            st.control_points,
            corrected(&run),
            run.delta_soc() * 100.0,
            t.elapsed().as_secs_f64()
        );
    }
    let u_oc = net.battery.at(soc0).u_oc;
    let kappa = dp_settings.s_max * u_oc * net.battery.capacity_as
        / lhv
        / (2.0 * dp_settings.end_tolerance_pct / 100.0);
    for (n_soc, n_p, controls) in [
        (41, 7, 31),
        (61, 9, 41),
        (81, 11, 51),
        (101, 13, 61),
        (121, 15, 81),
    ] {
        let (l0, h0) = pad(lo[0], hi[0]);
        let (l1, h1) = pad(lo[1], hi[1]);
        let axes = [
            Axis {
                lo: soc0 - band / 100.0,
                hi: soc0 + band / 100.0,
                n: n_soc,
            },
            Axis {
                lo: l0,
                hi: h0,
                n: n_p,
            },
            Axis {
                lo: l1,
                hi: h1,
                n: n_p,
            },
        ];
        let t = std::time::Instant::now();
        let dp = Dp3::solve(net, axes, controls, soc0, kappa);
        let run = simulate_single(net, &mut Policy(&dp), soc0, false, "DP3").expect("DP3 runs");
        println!(
            "DP over SOC × U_fast × U_slow ({n_soc} × {n_p} × {n_p}, {controls} currents; U_fast {l0:.2}..{h0:.2} V, U_slow {l1:.2}..{h1:.2} V): corrected {:.4} g, ΔSOC {:+.4} %, {:.1} s",
            corrected(&run),
            run.delta_soc() * 100.0,
            t.elapsed().as_secs_f64()
        );
    }
}
