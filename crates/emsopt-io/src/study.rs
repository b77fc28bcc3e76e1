//! Runs the strategies a scenario names and gathers what the outputs report.

use crate::error::{Error, Result};
use crate::scenario::Setup;
use emsopt_core::case1::dp::{solve_dp1, DpSettings};
use emsopt_core::case1::simulate::simulate_single;
use emsopt_core::case1::single::Single;
use emsopt_core::kernel::TorqueFactorCache;
use emsopt_core::simulate::Totals;
use emsopt_core::strategy::{Case, Strategy};
pub use emsopt_core::study::{Detail, Run};
use std::time::Instant;

/// One strategy's result.
#[derive(Clone, Debug)]
pub struct StrategyResult {
    /// Which strategy.
    pub strategy: Strategy,
    /// The run, with its per-step history when the study kept it ([`run_keeping`]).
    pub run: Run,
    /// Wall time of the solve, ms (the only figure that varies between runs).
    pub solve_time_ms: f64,
    /// What the strategy reports beyond the run (OPTI's co-states and passes, RT's final
    /// estimate), in its own type.
    pub detail: Detail,
}

impl StrategyResult {
    /// A result with nothing beyond its run.
    pub fn new(strategy: Strategy, run: Run) -> Self {
        StrategyResult {
            strategy,
            run,
            solve_time_ms: 0.0,
            detail: Detail::None,
        }
    }

    /// Totals of the run.
    pub fn totals(&self) -> &Totals {
        self.run.totals()
    }

    /// The strategy's name (BL1, OPTI2, …).
    pub fn name(&self) -> &'static str {
        self.strategy.name()
    }

    /// The strategy's case study.
    pub fn case(&self) -> Case {
        self.strategy.case
    }

    /// Constant co-state (OPTI) or final estimate (RT) of the battery, J.
    pub fn lambda(&self) -> Option<f64> {
        self.detail.lambda1_j()
    }

    /// The matching equivalence factor s1.
    pub fn s(&self) -> Option<f64> {
        self.detail.s1()
    }

    /// Full passes of the cycle an OPTI used.
    pub fn iterations(&self) -> Option<usize> {
        self.detail.iterations()
    }

    /// For OPTI1 when ΔSOC(s1) jumps over zero: the other side (s1, ΔSOC, corrected fuel kg).
    pub fn other_side(&self) -> Option<(f64, f64, f64)> {
        self.detail.other_side()
    }

    /// For an OPTI: whether its tolerances were met.
    pub fn converged(&self) -> Option<bool> {
        self.detail.converged()
    }

    /// For OPTI2: the supercapacitor's equivalence factor at the cycle's end, the price a
    /// net change of its energy is corrected at ([`emsopt_core::case2::opti::Opti2::s2_end`]).
    pub fn s_supercap(&self) -> Option<f64> {
        self.detail.s_supercap()
    }
}

/// All results of a study.
#[derive(Clone, Debug)]
pub struct Study {
    /// Per strategy that ran, in the scenario's order.
    pub results: Vec<StrategyResult>,
    /// The strategies that failed, with why; the others' results are kept.
    pub failures: Vec<Failure>,
}

/// A strategy that could not be run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Failure {
    /// The strategy.
    #[serde(rename = "name")]
    pub strategy: Strategy,
    /// Why.
    pub error: String,
}

/// DP1 at one grid resolution.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct DpPoint {
    /// SOC grid points.
    pub soc_points: usize,
    /// Alternator currents per step.
    pub control_points: usize,
    /// Fuel, g.
    pub fuel_g: f64,
    /// SOC(T) − SOC(0), %.
    pub delta_soc_pct: f64,
    /// Fuel corrected for ΔSOC at `price`, g.
    pub fuel_corrected_g: f64,
    /// Solve time, ms.
    pub solve_time_ms: f64,
}

/// DP1's convergence in both of its grids.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct DpConvergence {
    /// At the scenario's control grid: a quarter, half and the full SOC grid.
    pub soc_grid: Vec<DpPoint>,
    /// At the scenario's SOC grid: half, the full, twice and four times the control grid.
    pub control_grid: Vec<DpPoint>,
    /// The scenario's DP1's estimated grid error, g of corrected fuel: the change from half
    /// to the full SOC grid plus the change from the full to four times the control grid
    /// (both errors shrink with the grid, so each change bounds what is left, roughly).
    pub grid_error_g: f64,
    /// The same, % of the corrected fuel.
    pub grid_error_pct: f64,
}

/// DP1 at a quarter, half and the full SOC grid of the scenario, and at half, twice and four
/// times its control grid; `price` is the fuel price of stored energy used to correct for
/// the small ΔSOC.
pub fn dp_convergence(setup: &Setup, price: f64) -> Result<DpConvergence> {
    if setup.powertrain.alternator.rate_limit_a_per_s.is_finite() {
        return Err(Error::Scenario {
            path: setup.label.clone(),
            problem: "--dp-convergence measures DP1 over SOC only; with alternator.current_rate_limit_a_per_s DP1 runs over SOC × current ([strategies.dp_rate]): leave the flag out and compare two dp_rate grids by hand (docs/model.md)".into(),
        });
    }
    if setup.battery.polarisation.is_some() {
        return Err(Error::Scenario {
            path: setup.label.clone(),
            problem: "--dp-convergence measures DP1 over SOC only; on a polarising battery DP1 runs over SOC × the polarisation ([strategies.dp_polarised]), whose grids `cargo run --release -p emsopt-io --example dp_polarisation` compares (docs/model.md); leave the flag out, or set battery.polarisation.enabled = false".into(),
        });
    }
    let sc = &setup.scenario;
    let st = sc.strategies.dp.settings();
    // The largest grid of the study (four times the control grid) within DP's bounds.
    let mut largest = sc.strategies.clone();
    largest.run = vec![Strategy::DP1];
    largest.dp.control_points = 4 * st.control_points;
    crate::scenario::check_sizes(
        &format!(
            "{} (--dp-convergence: DP1 at 4 × strategies.dp.control_points)",
            setup.label
        ),
        &largest,
        setup.drive.len(),
        false,
    )?;
    let soc0 = sc.initial.soc_case1_pct / 100.0;
    let one = |soc_points: usize, control_points: usize| -> Result<DpPoint> {
        let cache = TorqueFactorCache::new(&setup.drive, control_points);
        let net = Single::new(&setup.drive, &setup.battery).with_cache(&cache);
        let t0 = Instant::now();
        let dp = solve_dp1(
            net,
            soc0,
            &DpSettings {
                soc_points,
                control_points,
                ..st
            },
        )
        .map_err(Error::model(format!("{}: DP1 convergence", setup.label)))?;
        let solve_time_ms = t0.elapsed().as_secs_f64() * 1e3;
        let run = simulate_single(net, &mut dp.policy(), soc0, false)
            .map_err(|e| Error::model(format!("{}: DP1", setup.label))(e.by(Strategy::DP1)))?;
        Ok(DpPoint {
            soc_points,
            control_points,
            fuel_g: run.totals.fuel_kg * 1e3,
            delta_soc_pct: run.delta_soc() * 100.0,
            fuel_corrected_g: run
                .totals
                .corrected_fuel_kg(price, setup.drive.lhv_j_per_kg)
                * 1e3,
            solve_time_ms,
        })
    };
    let (ns, nc) = (st.soc_points.max(9), st.control_points.max(3));
    let soc_grid = [(ns - 1) / 4 + 1, (ns - 1) / 2 + 1, ns]
        .into_iter()
        .map(|n| one(n, nc))
        .collect::<Result<Vec<_>>>()?;
    let full = soc_grid[2];
    let mut control_grid = vec![one(ns, (nc - 1) / 2 + 1)?, full];
    for m in [2, 4] {
        control_grid.push(one(ns, m * (nc - 1) + 1)?);
    }
    let grid_error_g = (soc_grid[2].fuel_corrected_g - soc_grid[1].fuel_corrected_g).abs()
        + (control_grid[3].fuel_corrected_g - full.fuel_corrected_g).abs();
    Ok(DpConvergence {
        grid_error_pct: grid_error_g / full.fuel_corrected_g * 100.0,
        grid_error_g,
        soc_grid,
        control_grid,
    })
}

/// Runs every strategy of the scenario.
pub fn run(setup: &Setup) -> Result<Study> {
    run_with(setup, &emsopt_core::progress::Silent)
}

/// [`run`], telling `progress` how the long solves (OPTI, DP) go.
pub fn run_with(setup: &Setup, progress: &dyn emsopt_core::progress::Progress) -> Result<Study> {
    run_keeping(setup, true, progress)
}

/// [`run_with`], keeping each strategy's per-step history (what the time series are written
/// from) only when `history`: without, memory does not grow with the trip but for the
/// model itself, DP's checkpoints and OPTI's passes, which keep theirs.
pub fn run_keeping(
    setup: &Setup,
    history: bool,
    progress: &dyn emsopt_core::progress::Progress,
) -> Result<Study> {
    let points = setup.scenario.strategies.grid.points;
    let model = setup.model();
    emsopt_core::study::with_context(model, points, history, progress, |ctx| {
        let mut results = Vec::new();
        let mut failures = Vec::new();
        for solver in &setup.strategies {
            let strategy = solver.strategy();
            let t0 = Instant::now();
            if progress.cancelled() {
                return Err(Error::Cancelled);
            }
            // One strategy's failure (a shooting that finds no admissible trial, DP refusing
            // a rate limit) ends that strategy only; a stop asked for ends the study.
            match solver.run(ctx) {
                Ok(o) => results.push(StrategyResult {
                    strategy,
                    run: o.run,
                    solve_time_ms: t0.elapsed().as_secs_f64() * 1e3,
                    detail: o.detail,
                }),
                Err(_) if progress.cancelled() => return Err(Error::Cancelled),
                Err(e) => failures.push(Failure {
                    strategy,
                    error: failed(setup, strategy, e).to_string(),
                }),
            }
        }
        Ok(Study { results, failures })
    })
}

/// A strategy's error as the study reports it: a refusal names the scenario, any other
/// failure the scenario and the strategy.
fn failed(setup: &Setup, strategy: Strategy, e: emsopt_core::Error) -> Error {
    match e {
        emsopt_core::Error::Refused { .. } => Error::Scenario {
            path: setup.label.clone(),
            problem: e.to_string(),
        },
        e => Error::model(format!("{}: strategy {}", setup.label, strategy.name()))(e.by(strategy)),
    }
}
