//! Electrical loads: the auxiliary current and the electric supercharger (eSC).
//!
//! Both are inputs of every strategy, known per step. The eSC generator is an
//! **assumption** (no public eSC load trace exists): the engine controller fires the eSC
//! at a tip-in, when the torque demand rises to a large fraction of the full-load torque
//! at low engine speed, for a fixed burst, and not again before a recovery time.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// Parameters of the assumed eSC generator.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EscGenerator {
    /// Electrical power of the eSC while it runs, W.
    pub power_w: f64,
    /// Voltage used to turn the power into a current, V.
    pub nominal_voltage_v: f64,
    /// Burst length, s.
    pub duration_s: f64,
    /// Fires when the demanded engine torque exceeds this fraction of full load, –.
    pub load_threshold: f64,
    /// … and the engine runs below this speed, rpm.
    pub max_engine_speed_rpm: f64,
    /// Shortest time from the end of one burst to the start of the next, s.
    pub recovery_s: f64,
}

impl Default for EscGenerator {
    fn default() -> Self {
        EscGenerator {
            power_w: 2000.0,
            nominal_voltage_v: 13.5,
            duration_s: 3.0,
            load_threshold: 0.6,
            max_engine_speed_rpm: 3000.0,
            recovery_s: 10.0,
        }
    }
}

impl EscGenerator {
    /// Checks the figures.
    pub fn validate(&self) -> Result<()> {
        let f = [
            ("loads.esc.power_w", self.power_w, false),
            ("loads.esc.nominal_voltage_v", self.nominal_voltage_v, true),
            ("loads.esc.duration_s", self.duration_s, false),
            ("loads.esc.load_threshold", self.load_threshold, false),
            (
                "loads.esc.max_engine_speed_rpm",
                self.max_engine_speed_rpm,
                false,
            ),
            ("loads.esc.recovery_s", self.recovery_s, false),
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

    /// The eSC current per step, A, from the start time, length, demanded-load fraction
    /// and engine speed (rpm) of every step. A tip-in is a step whose load fraction crosses
    /// the threshold from below.
    pub fn currents(&self, steps: impl Iterator<Item = (f64, f64, f64, f64)>) -> Vec<f64> {
        let i_on = self.power_w / self.nominal_voltage_v;
        let mut out = Vec::new();
        let mut on_until = f64::NEG_INFINITY;
        let mut ready_at = f64::NEG_INFINITY;
        let mut prev_load = f64::INFINITY;
        for (t, dt, load, rpm) in steps {
            let tip_in = load > self.load_threshold && prev_load <= self.load_threshold;
            if t >= on_until && tip_in && t >= ready_at && rpm < self.max_engine_speed_rpm {
                on_until = t + self.duration_s;
                ready_at = on_until + self.recovery_s;
            }
            // Share of the step during which the eSC runs.
            let share = ((on_until - t) / dt).clamp(0.0, 1.0);
            out.push(i_on * share);
            prev_load = load;
        }
        out
    }
}

/// Checks a load current series.
pub fn validate_current(name: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite() || *v < 0.0) {
        Some(i) => Err(Error::Parameter {
            name: format!("{name}[{i}]"),
            value: values[i],
            problem: "load currents must be finite and ≥ 0 A".into(),
        }),
        None => Ok(()),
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
        let i: Vec<f64> = g.currents(
            load.iter()
                .enumerate()
                .map(|(k, &l)| (k as f64, 1.0, l, 2000.0)),
        );
        let on = 2000.0 / 13.5;
        let want = [0.0, on, on, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, on, on];
        for (a, b) in i.iter().zip(want) {
            assert!((a - b).abs() < 1e-12, "{i:?}");
        }
        // High engine speed: never fires.
        let i: Vec<f64> = g.currents(
            load.iter()
                .enumerate()
                .map(|(k, &l)| (k as f64, 1.0, l, 4000.0)),
        );
        assert!(i.iter().all(|&x| x == 0.0));
    }
}
