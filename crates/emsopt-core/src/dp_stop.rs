//! Start-stop in the DPs' grids: the engine's state as one more coordinate of every layer, and
//! one step's choice among running, staying off and cranking by the cost to go
//! (docs/model.md, "Start-stop").
//!
//! The state at a step's start is an [`Engine`]: running and free to stop, stopped, or
//! restarted in the present standstill (it may not stop again before the car has moved:
//! [`crate::drive::Drive::may_stop`]). At a step where the engine may stop, the value is the
//! least of
//!
//! - running (not from stopped): the best control's `ṁ·Δt + J_{k+1}(x', Running)`;
//! - off, where each case's `stop_choice` allows it: `ṁ_off·Δt + J_{k+1}(x', Stopped)`;
//! - crank, where it keeps every limit: `ṁ_crank·Δt + J_{k+1}(x', Cranked)`;
//!
//! the choices each case's `start_stop_step` offers in every forward loop. Elsewhere the
//! engine runs into the running state (the restarted one while the standstill lasts), and
//! the stopped state is unreachable: its cost is the infeasible one. A DP with start-stop
//! keeps [`ENGINE_STATES`] sub-layers per layer.

use crate::dp_layers::INFEASIBLE_KG;
use crate::drive::{Drive, StartStop};
use crate::flows::BusFlows;
use emsopt_controller::start_stop::{EngineMode, Standstill, StopChoice};

/// The engine's state at a step's start: the sub-layer of a DP with start-stop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Engine {
    /// Running, and free to stop at this standstill.
    Running = 0,
    /// Stopped.
    Stopped = 1,
    /// Restarted in the present standstill.
    Cranked = 2,
}

/// Sub-layers per layer of a DP with start-stop.
pub const ENGINE_STATES: usize = 3;

/// Sub-layers per layer of a DP on a drive with start-stop (`start_stop`) or without.
pub fn engine_states(start_stop: bool) -> usize {
    if start_stop {
        ENGINE_STATES
    } else {
        1
    }
}

/// Engine state `e`'s part of a layer of `engines` sub-layers of `n` values each.
#[inline(always)]
pub(crate) fn sub_layer(layer: &[f64], e: Engine, engines: usize, n: usize) -> &[f64] {
    &layer[(e as usize).min(engines - 1) * n..][..n]
}

/// The states of the sub-layers, in order.
pub(crate) const ENGINES: [Engine; ENGINE_STATES] =
    [Engine::Running, Engine::Stopped, Engine::Cranked];

/// The cost of a state nothing reaches or nothing leaves, kg.
pub(crate) const UNREACHABLE_KG: f64 = 2.0 * INFEASIBLE_KG;

/// The least of the allowed choices at a step where the engine may stop: `run` (the best
/// running value, `None` when not allowed or no current is admissible), off and crank
/// (their flows in `c`, valued by `then(flows, sub-layer)`), ties keeping the first in that
/// order. `(value, mode)`, the value [`UNREACHABLE_KG`] when nothing is allowed.
pub(crate) fn choose<F: core::ops::Deref<Target = BusFlows>>(
    c: &StopChoice<F>,
    dt: f64,
    run: Option<f64>,
    then: impl Fn(&F, Engine) -> f64,
) -> (f64, EngineMode) {
    let mut best = (UNREACHABLE_KG, EngineMode::Running);
    let mut consider = |v: f64, mode: EngineMode| {
        if v < best.0 {
            best = (v, mode);
        }
    };
    if let Some(v) = run.filter(|_| !c.stopped) {
        consider(v, EngineMode::Running);
    }
    if let Some(f) = &c.off {
        consider(f.cost_rate * dt + then(f, Engine::Stopped), EngineMode::Off);
    }
    if let Some(f) = &c.crank {
        consider(
            f.cost_rate * dt + then(f, Engine::Cranked),
            EngineMode::Crank,
        );
    }
    best
}

/// The backward value of state `e` at step `k` of `drive`: `run(e')`, the best running value
/// into sub-layer `e'` (`None`: no admissible control); `choice(figures, standstill,
/// stopped)`, what the step's net offers where the engine may stop; `then(flows, e')`, the
/// cost to go after a stopped step's flows; `dt` the step, s.
pub(crate) fn backward_value<F: core::ops::Deref<Target = BusFlows>>(
    drive: &Drive,
    k: usize,
    e: Engine,
    dt: f64,
    run: impl FnOnce(Engine) -> Option<f64>,
    choice: impl FnOnce(&StartStop, Standstill, bool) -> StopChoice<F>,
    then: impl Fn(&F, Engine) -> f64,
) -> f64 {
    let cranked = e == Engine::Cranked && drive.standstill(k).is_some();
    match drive.may_stop(k, cranked) {
        None if e == Engine::Stopped => UNREACHABLE_KG,
        None => run(if cranked {
            Engine::Cranked
        } else {
            Engine::Running
        })
        .unwrap_or(UNREACHABLE_KG),
        Some((ss, st)) => {
            let stopped = e == Engine::Stopped;
            let c = choice(&ss, st, stopped);
            let run = if stopped { None } else { run(Engine::Running) };
            choose(&c, dt, run, then).0
        }
    }
}

/// A DP policy's engine state along its forward pass: whether it restarted the engine in
/// the present standstill, which picks the sub-layer a running step goes to.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Restarted(bool);

impl Restarted {
    /// The sub-layer a running step `k` goes to (the restart forgotten once the car moves).
    pub(crate) fn running_into(&mut self, net_standing: bool) -> Engine {
        if !net_standing {
            self.0 = false;
        }
        if self.0 {
            Engine::Cranked
        } else {
            Engine::Running
        }
    }

    /// Told the mode chosen at a step where the engine may stop.
    pub(crate) fn chose(&mut self, mode: EngineMode) {
        self.0 |= mode == EngineMode::Crank;
    }
}

/// The other engine states of a layer whose step can only run the engine, from its running
/// values `run`: stopped unreachable, restarted the same as running (`rest` holds the
/// stopped then the restarted sub-layer; empty without start-stop).
pub(crate) fn fill_running_only(run: &[f64], rest: &mut [f64]) {
    if rest.is_empty() {
        return;
    }
    let (stopped, cranked) = rest.split_at_mut(run.len());
    stopped.fill(UNREACHABLE_KG);
    cranked.copy_from_slice(run);
}
