//! A strategy as a type ([`Solve`]): its settings are its own fields, it runs on what every
//! strategy of a study shares ([`Context`]) and returns its run with what only it reports
//! ([`Outcome`], [`Detail`]). The strategies are each case's: [`crate::case1::bl1`],
//! [`crate::case1::opti`], [`crate::case1::rt1`], [`crate::case1::dp`] and the same four
//! under [`crate::case2`]. With [`crate::cpu`] it is one of the two shared modules that name
//! both cases: a run is either case's.

use crate::battery::Battery;
use crate::case1::simulate::SingleRun;
use crate::case1::single::Single;
use crate::case2::dual::Dual;
use crate::case2::simulate::DualRun;
use crate::drive::{Drive, Powertrain};
use crate::kernel::TorqueFactorCache;
use crate::progress::Progress;
use crate::simulate::Totals;
use crate::strategy::Strategy;
use crate::supercap::{Dcdc, Supercap};

/// Where every run of a study starts, SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Start {
    /// Case 1's initial SOC, fraction.
    pub soc_case1: f64,
    /// Case 2's initial SOC, fraction.
    pub soc_case2: f64,
    /// The supercapacitor's initial voltage, V.
    pub u_c_v: f64,
}

/// The resolved model a study's strategies run on, borrowed.
#[derive(Clone, Copy, Debug)]
pub struct Model<'a> {
    /// The powertrain (the alternator's rate limit decides DP1's grid).
    pub powertrain: &'a Powertrain,
    /// The cycle through the powertrain, with the loads.
    pub drive: &'a Drive,
    /// The battery.
    pub battery: &'a Battery,
    /// The supercapacitor (case 2).
    pub supercap: &'a Supercap,
    /// The DC/DC converter (case 2).
    pub dcdc: &'a Dcdc,
    /// The initial states.
    pub start: Start,
}

impl Model<'_> {
    /// Whether the alternator's current has a rate limit (a state of DP1's grid).
    pub fn rate_limited(&self) -> bool {
        self.powertrain.alternator.rate_limit_a_per_s.is_finite()
    }
}

/// What every strategy of a study runs on: the model, case 1's net with the search cache
/// of the study's grid, how far the work has got, and whether runs keep their history.
pub struct Context<'a> {
    /// The model.
    pub model: Model<'a>,
    single: Single<'a>,
    /// Told how the long solves (OPTI, DP) go; asked whether to stop.
    pub progress: &'a dyn Progress,
    /// Keep each run's per-step history (what time series are written from).
    pub history: bool,
}

impl<'a> Context<'a> {
    /// Case 1's net, with the torque factors of the study's search grid.
    pub fn single(&self) -> Single<'a> {
        self.single
    }

    /// Case 2's net.
    pub fn dual(&self) -> Dual<'a> {
        Dual {
            drive: self.model.drive,
            battery: self.model.battery,
            supercap: self.model.supercap,
            dcdc: self.model.dcdc,
        }
    }
}

/// Calls `f` with the context of a study whose step-wise searches have `points`
/// candidates: the search cache is built here when it fits
/// [`crate::case1::single::SEARCH_CACHE_BUDGET_BYTES`], else the factors are computed as
/// each search goes (the same bits).
pub fn with_context<R>(
    model: Model<'_>,
    points: usize,
    history: bool,
    progress: &dyn Progress,
    f: impl FnOnce(&Context<'_>) -> R,
) -> R {
    let cache = TorqueFactorCache::within_budget(model.drive, points);
    let single = Single::searching(model.drive, model.battery, cache.as_ref(), points);
    f(&Context {
        model,
        single,
        progress,
        history,
    })
}

/// A strategy: a type that holds its own settings and runs on a study's [`Context`].
pub trait Solve: core::fmt::Debug + Send + Sync {
    /// Which strategy it is (its paper name and case).
    fn strategy(&self) -> Strategy;

    /// Runs it over the whole drive. A strategy that cannot run on this model says why with
    /// [`crate::Error::Refused`].
    fn run(&self, ctx: &Context<'_>) -> crate::Result<Outcome>;
}

/// A run of either case study.
#[derive(Clone, Debug, PartialEq)]
pub enum Run {
    /// Case study 1.
    Single(SingleRun),
    /// Case study 2.
    Dual(DualRun),
}

impl Run {
    /// Totals.
    pub fn totals(&self) -> &Totals {
        match self {
            Run::Single(r) => &r.totals,
            Run::Dual(r) => &r.totals,
        }
    }

    /// `SOC(T) − SOC(0)`, fraction.
    pub fn delta_soc(&self) -> f64 {
        match self {
            Run::Single(r) => r.delta_soc(),
            Run::Dual(r) => r.delta_soc(),
        }
    }
}

/// A strategy's run and what only it reports.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// The run, with its per-step history when the context keeps it.
    pub run: Run,
    /// What the strategy reports beyond the run.
    pub detail: Detail,
}

/// What a strategy reports beyond its run, in its own type.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Detail {
    /// Nothing (the baselines, DP).
    None,
    /// OPTI1's ([`crate::case1::opti::Opti1Detail`]).
    Opti1(crate::case1::opti::Opti1Detail),
    /// OPTI2's ([`crate::case2::opti::Opti2Detail`]).
    Opti2(crate::case2::opti::Opti2Detail),
    /// RT1's or RT2's battery co-state at the end ([`CostateEstimate`]).
    LambdaControl(CostateEstimate),
}

/// A λ-control's final estimate of the battery's co-state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CostateEstimate {
    /// λ1, J.
    pub lambda1_j: f64,
    /// The matching equivalence factor s1.
    pub s1: f64,
}

impl Detail {
    /// The battery's co-state λ1, J: OPTI's constant one, RT's final estimate.
    pub fn lambda1_j(&self) -> Option<f64> {
        match self {
            Detail::None => None,
            Detail::Opti1(d) => Some(d.lambda1_j),
            Detail::Opti2(d) => Some(d.lambda1_j),
            Detail::LambdaControl(d) => Some(d.lambda1_j),
        }
    }

    /// The matching equivalence factor s1.
    pub fn s1(&self) -> Option<f64> {
        match self {
            Detail::None => None,
            Detail::Opti1(d) => Some(d.s1),
            Detail::Opti2(d) => Some(d.s1),
            Detail::LambdaControl(d) => Some(d.s1),
        }
    }

    /// Full passes of the cycle an OPTI used.
    pub fn iterations(&self) -> Option<usize> {
        match self {
            Detail::Opti1(d) => Some(d.iterations),
            Detail::Opti2(d) => Some(d.iterations),
            Detail::None | Detail::LambdaControl(_) => None,
        }
    }

    /// Whether an OPTI met its tolerances (OPTI1: ΔSOC(s1) did not jump over zero).
    pub fn converged(&self) -> Option<bool> {
        match self {
            Detail::Opti1(d) => Some(d.other_side.is_none()),
            Detail::Opti2(d) => Some(d.converged),
            Detail::None | Detail::LambdaControl(_) => None,
        }
    }

    /// OPTI1's other side when ΔSOC(s1) jumped over zero: (s1, ΔSOC, corrected fuel kg).
    pub fn other_side(&self) -> Option<(f64, f64, f64)> {
        match self {
            Detail::Opti1(d) => d.other_side,
            _ => None,
        }
    }

    /// OPTI2's supercapacitor equivalence factor at the cycle's end, the price a net change
    /// of its energy is corrected at; `None` when the run has no steps.
    pub fn s_supercap(&self) -> Option<f64> {
        match self {
            Detail::Opti2(d) => d.s2_end.is_finite().then_some(d.s2_end),
            _ => None,
        }
    }
}
