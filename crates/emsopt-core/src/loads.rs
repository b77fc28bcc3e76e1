//! Electrical loads: the auxiliary load and the electric supercharger (eSC), each a power
//! drawn at its bus voltage or a current (spec section 2).
//!
//! Both are inputs of every strategy, known per step. The eSC generator is an
//! **assumption** (no public eSC load trace exists): the engine controller fires the eSC
//! at a tip-in, when the torque demand rises to a large fraction of the full-load torque
//! at low engine speed, for a fixed burst, and not again before a recovery time.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// How a load draws from its bus.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Drawn {
    /// A power, W, at whatever the bus voltage is (`I = P/U`).
    #[default]
    Power,
    /// A current, A, whatever the bus voltage is.
    Current,
}

impl Drawn {
    /// `"power"` or `"current"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Drawn::Power => "power",
            Drawn::Current => "current",
        }
    }
}

/// The assumed eSC generator's highest engine speed for a burst, rpm.
pub const ESC_MAX_ENGINE_SPEED_RPM: f64 = 3000.0;

/// Parameters of the assumed eSC generator.
#[derive(Clone, Debug, PartialEq)]
pub struct EscGenerator {
    /// Electrical power of the eSC while it runs, W.
    pub power_w: f64,
    /// `"power"`: the eSC draws `power_w` at its bus voltage; `"current"`: it draws the
    /// current `power_w/nominal_voltage_v` at any voltage (the first revision's load).
    pub drawn_as: Drawn,
    /// Voltage that turns the power into a current with `drawn_as = "current"`, V.
    pub nominal_voltage_v: f64,
    /// Burst length, s.
    pub duration_s: f64,
    /// Fires when the demanded engine torque exceeds this fraction of full load, –.
    pub load_threshold: f64,
    /// … and the engine runs below this speed, rad/s.
    pub max_engine_speed_radps: f64,
    /// Shortest time from the end of one burst to the start of the next, s.
    pub recovery_s: f64,
}

impl Default for EscGenerator {
    fn default() -> Self {
        EscGenerator {
            power_w: 2000.0,
            drawn_as: Drawn::Power,
            nominal_voltage_v: 13.5,
            duration_s: 3.0,
            load_threshold: 0.6,
            max_engine_speed_radps: ESC_MAX_ENGINE_SPEED_RPM * crate::alternator::RPM,
            recovery_s: 10.0,
        }
    }
}

impl EscGenerator {
    /// Checks the figures.
    pub fn validate(&self) -> Result<()> {
        let f = [
            ("power_w", self.power_w, false),
            ("nominal_voltage_v", self.nominal_voltage_v, true),
            ("duration_s", self.duration_s, false),
            ("load_threshold", self.load_threshold, false),
            ("max_engine_speed_radps", self.max_engine_speed_radps, false),
            ("recovery_s", self.recovery_s, false),
        ];
        for (name, v, strictly) in f {
            if !v.is_finite() || v < 0.0 || (strictly && v == 0.0) {
                return Err(Error::Parameter {
                    name: name.into(),
                    value: v,
                    problem: "must be a finite, non-negative number (voltage positive)".into(),
                });
            }
        }
        Ok(())
    }

    /// The eSC's draw per step, its current part (A) and power part (W), from the start
    /// time, length, demanded-load fraction and engine speed (rad/s) of every step. A tip-in is
    /// a step whose load fraction crosses the threshold from below; a step partly covered
    /// by a burst draws that share of it.
    pub fn draws(&self, steps: impl Iterator<Item = (f64, f64, f64, f64)>) -> Vec<(f64, f64)> {
        self.shares(steps)
            .into_iter()
            .map(|share| match self.drawn_as {
                Drawn::Power => (0.0, self.power_w * share),
                Drawn::Current => (self.power_w / self.nominal_voltage_v * share, 0.0),
            })
            .collect()
    }

    /// The share of each step during which the eSC runs, –.
    fn shares(&self, steps: impl Iterator<Item = (f64, f64, f64, f64)>) -> Vec<f64> {
        let mut out = Vec::new();
        let mut on_until = f64::NEG_INFINITY;
        let mut ready_at = f64::NEG_INFINITY;
        let mut prev_load = f64::INFINITY;
        for (t, dt, load, omega) in steps {
            let tip_in = load > self.load_threshold && prev_load <= self.load_threshold;
            if t >= on_until && tip_in && t >= ready_at && omega < self.max_engine_speed_radps {
                on_until = t + self.duration_s;
                ready_at = on_until + self.recovery_s;
            }
            out.push(((on_until - t) / dt).clamp(0.0, 1.0));
            prev_load = load;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fires_on_tip_in_with_recovery() {
        let g = EscGenerator {
            duration_s: 2.0,
            recovery_s: 3.0,
            ..Default::default()
        };
        let load = [0.1, 0.7, 0.8, 0.9, 0.2, 0.7, 0.1, 0.1, 0.1, 0.1, 0.7, 0.7];
        let steps = |rpm: f64| {
            load.iter()
                .enumerate()
                .map(move |(k, &l)| (k as f64, 1.0, l, rpm * crate::alternator::RPM))
        };
        let d = g.draws(steps(2000.0));
        let want = [0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0];
        for (&(i, p), w) in d.iter().zip(want) {
            assert_eq!((i, p), (0.0, 2000.0 * w), "{d:?}");
        }
        // Drawn as a current: power over the nominal voltage, whatever the bus voltage.
        let c = EscGenerator {
            drawn_as: Drawn::Current,
            ..g.clone()
        };
        for (&(i, p), w) in c.draws(steps(2000.0)).iter().zip(want) {
            assert!((i - 2000.0 / 13.5 * w).abs() < 1e-12 && p == 0.0);
        }
        // High engine speed: never fires.
        assert!(g.draws(steps(4000.0)).iter().all(|&x| x == (0.0, 0.0)));
    }
}
