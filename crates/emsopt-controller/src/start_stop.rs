//! Start-stop: the engine off at standstill, the battery carrying the whole net, and the
//! restart's cranking event (issue 35; docs/model.md, "Start-stop").
//!
//! A step of a standstill (speed zero, clutch open) at which the car has stood for at least
//! [`StartStop::delay_s`] may run the engine in one of three [`EngineMode`]s:
//!
//! - `Running`: the engine idles and the strategy chooses the alternator current;
//! - `Off`: no fuel, no alternator; the battery supplies every load;
//! - `Crank`: `Off`, and the starter restarts the engine within the step: the battery also
//!   carries the starter current `I_crank` for `t_crank` (its mean `I_crank·t_crank/Δt`
//!   over the step, a load like the others), the bus dips to
//!   `U_crank = U_oc − U_p − R_0·(I_loads + I_crank)` (the ohmic resistance: the
//!   polarisation branches do not move within a cranking), and the restart burns
//!   `restart_idle_s` seconds of the step's idle fuel.
//!
//! The last step of a standstill (the driver moves off at its end) cranks if the engine is
//! off; an engine that cranked stays on until the car has moved. An engine may stay off
//! only while a crank at the next step, at the SOC this step leaves, would keep every limit
//! ([`StopChoice::off`] is `None` otherwise): no strategy can stop where the restart would
//! break the voltage or SOC limits.

/// The start-stop system's figures, SI.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct StartStop {
    /// Standing time before the engine may stop, s.
    pub delay_s: f64,
    /// The rule's lowest SOC to stop the engine, or to keep it stopped, fraction.
    pub min_soc: f64,
    /// Lowest bus voltage a cranking may leave, V.
    pub min_cranking_voltage_v: f64,
    /// Starter current while cranking, A.
    pub crank_current_a: f64,
    /// Cranking time, s (at most a step).
    pub crank_duration_s: f64,
    /// Restart fuel as seconds of the step's idle fuel, s.
    pub restart_idle_s: f64,
    /// Standing time ahead that a causal strategy, which cannot know it, weighs a stop
    /// against, s.
    pub expected_standstill_s: f64,
    /// How the optimising strategies (OPTI1, RT1) decide the stops.
    pub decision: StopDecision,
}

impl StartStop {
    /// The starter's mean current over a step of `dt_s` seconds that cranks, A:
    /// `I_crank·t_crank/Δt` (0 when the step does not crank).
    #[inline]
    pub fn mean_crank_current(&self, crank: bool, dt_s: f64) -> f64 {
        if crank {
            self.crank_current_a * self.crank_duration_s / dt_s
        } else {
            0.0
        }
    }

    /// Checks a crank's bus voltage `u_crank` (V; `None`: the battery cannot deliver the
    /// starter current, `no_power` says by how much) against `min_cranking_voltage_v`.
    #[inline]
    pub fn check_cranking(
        &self,
        u_crank: Option<f64>,
        no_power: impl FnOnce() -> crate::flows::Infeasible,
    ) -> Result<(), crate::flows::Infeasible> {
        let u = u_crank.ok_or_else(no_power)?;
        if u < self.min_cranking_voltage_v {
            return Err(crate::flows::Infeasible::CrankingVoltage {
                u_v: u,
                min_v: self.min_cranking_voltage_v,
            });
        }
        Ok(())
    }

    /// The bus flows of a step the engine spends stopped (restarting at its end when
    /// `crank`), the same for both cases: no alternator and no engine torque, the battery
    /// at `i_bat` (A; its source resistance `r`, Ω, and stored current `i_stored`, A, the
    /// case's battery checks gave), the fuel and emissions of `restart_idle_s` seconds of
    /// idle when it cranks; `p_loads` gives the loads' power (W) at the bus voltage.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn stopped_bus(
        &self,
        view: &crate::step::StepView<'_>,
        bat: &crate::battery::BatteryAt,
        i_bat: f64,
        r: f64,
        i_stored: f64,
        crank: bool,
        p_loads: impl FnOnce(f64) -> f64,
    ) -> crate::flows::BusFlows {
        let restart = if crank {
            self.restart_idle_s / view.step.dt_s
        } else {
            0.0
        };
        let idle = 0.0;
        let (fuel, cost) = view.fuel_and_cost_rates(idle);
        let u_bat = bat.u_src - r * i_bat;
        let u_p = bat.pol.mean(i_bat);
        crate::flows::BusFlows {
            i_alt: 0.0,
            i_bat,
            i_stored,
            charge_limit_a: bat.charge_limit_a,
            u_oc: bat.u_oc,
            u_bat,
            eta_alt: 0.0,
            p_alt_e: 0.0,
            p_alt_m: 0.0,
            t_alt: 0.0,
            t_ice: 0.0,
            fuel_rate: restart * fuel,
            cost_rate: restart * cost,
            emissions: view.emission_rates(idle).map(|m| restart * m),
            p_brake: 0.0,
            p_gb_loss: 0.0,
            p_clutch_loss: 0.0,
            p_bat_loss: bat.ohmic(i_bat) * i_bat * i_bat,
            u_p,
            p_pol: u_p * i_bat,
            p_loads: p_loads(u_bat),
        }
    }
}

/// How an optimising strategy decides whether to stop.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum StopDecision {
    /// By the Hamiltonian, with the alternator current ([`pmp_mode`]).
    #[default]
    Optimal,
    /// By the production rule ([`StopChoice::rule`]), as the baselines: what the optimal
    /// decision adds is then measured against it.
    Rule,
}

/// Where a step stands in its standstill.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Standstill {
    /// Time stood at the step's start, s.
    pub standing_s: f64,
    /// Whether the car moves off at the step's end (the driver asks for the restart).
    pub launch: bool,
    /// Standing time left from the step's start, s, when known in advance (a cycle driven
    /// offline); `None` for a causal controller.
    pub remaining_s: Option<f64>,
}

/// Where the engine may be stopped: at a standstill step stood for at least the delay,
/// unless the engine was already restarted in this standstill (`cranked`): the system's
/// figures and the step's place, or `None`. One rule for the simulations and the C ABI.
#[inline]
pub fn may_stop(
    start_stop: Option<StartStop>,
    standstill: Option<Standstill>,
    cranked: bool,
) -> Option<(StartStop, Standstill)> {
    let ss = start_stop?;
    let st = standstill?;
    (!cranked && st.standing_s >= ss.delay_s - 1e-9).then_some((ss, st))
}

/// The engine over one step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum EngineMode {
    /// Running: idling at standstill, or driving.
    #[default]
    Running,
    /// Stopped over the whole step.
    Off,
    /// Stopped, and restarted by the starter within the step.
    Crank,
}

impl EngineMode {
    /// Whether the engine is stopped over (most of) the step.
    #[inline]
    pub fn is_stopped(self) -> bool {
        self != EngineMode::Running
    }
}

/// What a strategy may choose from at a step where the engine may be stopped: the flows of
/// each feasible stopped mode, computed by the plant, and where the step stands.
#[derive(Clone, Copy, Debug)]
pub struct StopChoice<F> {
    /// The system's figures.
    pub start_stop: StartStop,
    /// The step's place in its standstill.
    pub standstill: Standstill,
    /// Whether the engine is stopped at the step's start.
    pub stopped: bool,
    /// The flows with the engine off over the step, when staying off is allowed (not the
    /// last step, and a crank at the next step would still keep every limit).
    pub off: Option<F>,
    /// The flows of a crank within the step, when it keeps every limit.
    pub crank: Option<F>,
}

impl<F> StopChoice<F> {
    /// What a strategy may choose from at a step where the engine may stop: the crank's
    /// flows `crank` (when it keeps every limit), and staying off, whose flows `off` gives
    /// (asked only where the step is not the launch; `None` where staying off, or a crank at
    /// the next step from the state it leaves, would break a limit).
    pub fn offer(
        start_stop: StartStop,
        standstill: Standstill,
        stopped: bool,
        off: impl FnOnce() -> Option<F>,
        crank: Option<F>,
    ) -> Self {
        StopChoice {
            start_stop,
            standstill,
            stopped,
            off: if standstill.launch { None } else { off() },
            crank,
        }
    }

    /// The mode the system runs for a controller's `wish`, its protections first: a stopped
    /// engine that may not stay off (the launch, or a crank that would no longer keep its
    /// limits) cranks, and so does one asked to run; a running engine that may not stay off
    /// keeps running.
    pub fn protect(&self, wish: EngineMode) -> EngineMode {
        match (wish, self.stopped) {
            (EngineMode::Off, true) if self.off.is_none() => EngineMode::Crank,
            (EngineMode::Off, false) if self.off.is_none() => EngineMode::Running,
            (EngineMode::Running, true) => EngineMode::Crank,
            (m, _) => m,
        }
    }

    /// The production rule (BL1, BL2): stop, and stay stopped, while the SOC is at least
    /// `min_soc` and staying off is allowed; crank at the end, or as soon as either fails.
    pub fn rule(&self, soc: f64) -> EngineMode {
        let soc_ok = soc >= self.start_stop.min_soc;
        match (self.stopped, self.off.is_some() && soc_ok) {
            (_, true) => EngineMode::Off,
            (true, false) => EngineMode::Crank,
            (false, false) => EngineMode::Running,
        }
    }
}

/// The PMP stop decision from the step's Hamiltonians, W: `h_run` idling at the best
/// alternator current, `h_off` stopped, `h_crank` stopped and cranking (`None`: that mode
/// is not allowed), over `ahead_s` seconds of standstill from the step's start (known
/// offline, expected online), steps of `dt_s`.
///
/// Running now and to the end costs `n·H_run·Δt` (n = `ahead_s/Δt` steps, the standstill's
/// steps alike); stopping now costs `(n−1)·H_off·Δt + H_crank·Δt`, the crank at the end.
/// Once stopped, the crank is paid either way: stay off while `H_off < H_run`.
pub fn pmp_mode(
    stopped: bool,
    h_run: Option<f64>,
    h_off: Option<f64>,
    h_crank: Option<f64>,
    ahead_s: f64,
    dt_s: f64,
) -> EngineMode {
    let n = (ahead_s / dt_s).max(1.0);
    match (stopped, h_run, h_off, h_crank) {
        // Stopped: stay off while cheaper than running; crank when off is not allowed.
        (true, Some(run), Some(off), _) if off < run => EngineMode::Off,
        (true, None, Some(_), _) => EngineMode::Off,
        (true, _, _, _) => EngineMode::Crank,
        (false, Some(run), Some(off), Some(crank)) => {
            if (n - 1.0) * off + crank < n * run {
                EngineMode::Off
            } else {
                EngineMode::Running
            }
        }
        (false, None, Some(_), _) => EngineMode::Off,
        (false, None, None, Some(_)) => EngineMode::Crank,
        _ => EngineMode::Running,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SS: StartStop = StartStop {
        delay_s: 2.0,
        min_soc: 0.6,
        min_cranking_voltage_v: 8.0,
        crank_current_a: 250.0,
        crank_duration_s: 0.4,
        restart_idle_s: 10.0,
        expected_standstill_s: 20.0,
        decision: StopDecision::Optimal,
    };

    fn choice(stopped: bool, off: bool, crank: bool) -> StopChoice<()> {
        StopChoice {
            start_stop: SS,
            standstill: Standstill {
                standing_s: 3.0,
                launch: false,
                remaining_s: None,
            },
            stopped,
            off: off.then_some(()),
            crank: crank.then_some(()),
        }
    }

    #[test]
    fn the_rule_stops_above_its_soc_and_cranks_when_it_may_not_stay_off() {
        assert_eq!(choice(false, true, true).rule(0.7), EngineMode::Off);
        assert_eq!(choice(false, true, true).rule(0.5), EngineMode::Running);
        assert_eq!(choice(true, true, true).rule(0.5), EngineMode::Crank);
        assert_eq!(choice(true, false, true).rule(0.7), EngineMode::Crank);
        assert_eq!(choice(false, false, true).rule(0.7), EngineMode::Running);
    }

    #[test]
    fn the_system_overrides_a_wish_it_cannot_keep() {
        use EngineMode::{Crank, Off, Running};
        // Stopped: staying off where it may not, or asking to run, is a crank.
        assert_eq!(choice(true, false, true).protect(Off), Crank);
        assert_eq!(choice(true, true, true).protect(Running), Crank);
        assert_eq!(choice(true, true, true).protect(Off), Off);
        // Running: a stop that may not stay off keeps it running; a crank is a crank.
        assert_eq!(choice(false, false, true).protect(Off), Running);
        assert_eq!(choice(false, true, true).protect(Off), Off);
        assert_eq!(choice(false, true, true).protect(Crank), Crank);
        // The launch is never offered staying off.
        let launch = Standstill {
            standing_s: 3.0,
            launch: true,
            remaining_s: None,
        };
        let c = StopChoice::offer(SS, launch, true, || Some(()), Some(()));
        assert!(c.off.is_none() && c.crank.is_some());
    }

    #[test]
    fn the_pmp_decision_weighs_the_crank_against_the_standstill_ahead() {
        // Idle 1000 W, off 400 W, crank step 7000 W: stopping for n steps costs
        // (n−1)·400 + 7000 against n·1000, worth it from n > 11.
        let m = |ahead| pmp_mode(false, Some(1000.0), Some(400.0), Some(7000.0), ahead, 1.0);
        assert_eq!(m(11.0), EngineMode::Running);
        assert_eq!(m(12.0), EngineMode::Off);
        // Once off, the crank is sunk: stay off while off is cheaper.
        assert_eq!(
            pmp_mode(true, Some(1000.0), Some(400.0), Some(7000.0), 1.0, 1.0),
            EngineMode::Off
        );
        assert_eq!(
            pmp_mode(true, Some(300.0), Some(400.0), Some(7000.0), 50.0, 1.0),
            EngineMode::Crank
        );
        // Not allowed to stay off: crank if stopped, run if not.
        assert_eq!(
            pmp_mode(true, Some(1000.0), None, Some(7000.0), 50.0, 1.0),
            EngineMode::Crank
        );
        assert_eq!(
            pmp_mode(false, Some(1000.0), None, Some(7000.0), 50.0, 1.0),
            EngineMode::Running
        );
    }
}
