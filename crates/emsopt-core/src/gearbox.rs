//! The manual gearbox and the shift rule used when a cycle prescribes no gear.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// A manual gearbox: overall ratios `R(k) = i_k·i_final` and a constant efficiency.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Gearbox {
    /// Gear ratios i_k, gear 1 first, –.
    pub ratios: Vec<f64>,
    /// Final drive ratio i_final, –.
    pub final_drive: f64,
    /// Efficiency η_gb in both directions, –.
    pub efficiency: f64,
}

impl Default for Gearbox {
    fn default() -> Self {
        Gearbox::saturn_5speed()
    }
}

impl Default for ShiftRule {
    fn default() -> Self {
        ShiftRule::eu_65_2012()
    }
}

impl Gearbox {
    /// ADVISOR TX_5SPD_SI ('92 Saturn 5-speed): [3.25 1.81 1.21 0.86 0.64] × 4.06, with a
    /// constant η_gb = 0.95 (an assumption: ADVISOR's map for this box is load dependent).
    pub fn saturn_5speed() -> Self {
        Gearbox {
            ratios: vec![3.25, 1.81, 1.21, 0.86, 0.64],
            final_drive: 4.06,
            efficiency: 0.95,
        }
    }

    /// Checks ratios and efficiency.
    pub fn validate(&self) -> Result<()> {
        if self.ratios.is_empty() || self.ratios.len() > 9 {
            return Err(Error::Parameter {
                name: "ratios".into(),
                value: self.ratios.len() as f64,
                problem: "give between 1 and 9 gear ratios".into(),
            });
        }
        for (i, &r) in self.ratios.iter().enumerate() {
            if !(r.is_finite() && r > 0.0) || (i > 0 && r >= self.ratios[i - 1]) {
                return Err(Error::Parameter {
                    name: format!("ratios[{i}]"),
                    value: r,
                    problem: "ratios must be positive and decrease from gear 1 upwards".into(),
                });
            }
        }
        if !(self.final_drive.is_finite() && self.final_drive > 0.0) {
            return Err(Error::Parameter {
                name: "final_drive".into(),
                value: self.final_drive,
                problem: "must be positive".into(),
            });
        }
        if !(self.efficiency > 0.0 && self.efficiency <= 1.0) {
            return Err(Error::Parameter {
                name: "efficiency".into(),
                value: self.efficiency,
                problem: "must lie in (0, 1]".into(),
            });
        }
        Ok(())
    }

    /// Number of forward gears.
    pub fn gears(&self) -> u8 {
        self.ratios.len() as u8
    }

    /// Overall ratio `R(k)` of gear `k ≥ 1`.
    pub fn overall(&self, k: u8) -> f64 {
        self.ratios[k as usize - 1] * self.final_drive
    }
}

/// Speed-based shift rule with hysteresis, corrected for engine speed and load.
///
/// From the previous gear, upshift while the mean speed of the step reaches the next
/// upshift speed, downshift while it is below the current gear's downshift speed. Then:
/// upshift while the engine would exceed its highest speed; downshift while it would run
/// below `min_engine_speed_radps` with the clutch closed; and downshift under load while
/// the engaged gear cannot deliver the demanded torque. At standstill the gearbox is in
/// neutral; in gear 1 below idle speed the clutch slips (traction) or opens.
#[derive(Clone, Debug, PartialEq)]
pub struct ShiftRule {
    /// Upshift speed from gear k to k+1, m/s (one per gear but the top one).
    pub upshift_mps: Vec<f64>,
    /// Downshift speed from gear k+1 to k, m/s: at most the upshift speed, the difference
    /// being the hysteresis.
    pub downshift_mps: Vec<f64>,
    /// Lowest engine speed with the clutch closed in gears ≥ 2, rad/s.
    pub min_engine_speed_radps: f64,
}

/// EU 65/2012 Annex I §4.2 standard upshift speeds, km/h, as the regulation states them.
pub const EU_65_2012_UPSHIFT_KMH: [f64; 4] = [15.0, 35.0, 50.0, 70.0];
/// The hysteresis below each upshift speed, km/h (assumed).
pub const ASSUMED_HYSTERESIS_KMH: f64 = 5.0;
/// Lowest engine speed in gear, rpm (assumed).
pub const ASSUMED_MIN_ENGINE_SPEED_RPM: f64 = 1000.0;

impl ShiftRule {
    /// EU 65/2012 Annex I §4.2 standard upshift speeds 15/35/50/70 km/h, a 5 km/h
    /// hysteresis and 1000 rpm lowest engine speed in gear (both assumptions).
    pub fn eu_65_2012() -> Self {
        ShiftRule::from_edge_units(
            &EU_65_2012_UPSHIFT_KMH,
            ASSUMED_HYSTERESIS_KMH,
            ASSUMED_MIN_ENGINE_SPEED_RPM,
        )
    }

    /// The rule from speeds as shift tables and scenarios give them: upshift speeds and the
    /// hysteresis in km/h, the lowest engine speed in rpm. The downshift speed is
    /// `(upshift − hysteresis) / 3.6`, so a speed on a km/h grid shifts where it did in
    /// km/h.
    pub fn from_edge_units(
        upshift_kmh: &[f64],
        hysteresis_kmh: f64,
        min_engine_speed_rpm: f64,
    ) -> Self {
        ShiftRule {
            upshift_mps: upshift_kmh.iter().map(|v| v / 3.6).collect(),
            downshift_mps: upshift_kmh
                .iter()
                .map(|v| (v - hysteresis_kmh) / 3.6)
                .collect(),
            min_engine_speed_radps: min_engine_speed_rpm * crate::alternator::RPM,
        }
    }

    /// Checks the rule against a gearbox.
    pub fn validate(&self, gears: u8) -> Result<()> {
        let n = self.upshift_mps.len();
        if n + 1 != gears as usize || self.downshift_mps.len() != n {
            return Err(Error::Parameter {
                name: "upshift_mps".into(),
                value: n as f64,
                problem: format!(
                    "a {gears}-speed gearbox needs {} upshift and as many downshift speeds",
                    gears - 1
                ),
            });
        }
        for (i, (&up, &down)) in self.upshift_mps.iter().zip(&self.downshift_mps).enumerate() {
            if !(up.is_finite() && up > 0.0) || (i > 0 && up <= self.upshift_mps[i - 1]) {
                return Err(Error::Parameter {
                    name: format!("upshift_mps[{i}]"),
                    value: up,
                    problem: "upshift speeds must be positive and increasing".into(),
                });
            }
            if !(down.is_finite() && down <= up) {
                return Err(Error::Parameter {
                    name: format!("downshift_mps[{i}]"),
                    value: down,
                    problem: "a downshift speed must be finite and at most its upshift speed"
                        .into(),
                });
            }
        }
        if !(self.min_engine_speed_radps.is_finite() && self.min_engine_speed_radps >= 0.0) {
            return Err(Error::Parameter {
                name: "min_engine_speed_radps".into(),
                value: self.min_engine_speed_radps,
                problem: "must be ≥ 0".into(),
            });
        }
        Ok(())
    }

    /// Gear chosen by speed alone from `prev` (≥ 1) at `v` m/s.
    pub fn by_speed(&self, prev: u8, v: f64) -> u8 {
        let top = self.upshift_mps.len() as u8 + 1;
        let mut g = prev.clamp(1, top);
        while g < top && v >= self.upshift_mps[g as usize - 1] {
            g += 1;
        }
        while g > 1 && v < self.downshift_mps[g as usize - 2] {
            g -= 1;
        }
        g
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hysteresis() {
        let r = ShiftRule::eu_65_2012();
        let at = |prev, kmh: f64| r.by_speed(prev, kmh / 3.6);
        assert_eq!(at(1, 14.9), 1);
        assert_eq!(at(1, 15.0), 2);
        assert_eq!(at(2, 12.0), 2);
        assert_eq!(at(2, 10.0), 2);
        assert_eq!(at(2, 9.9), 1);
        assert_eq!(at(1, 80.0), 5);
        assert_eq!(at(5, 20.0), 2);
        assert!(r.validate(5).is_ok());
        assert!(r.validate(6).is_err());
        assert!(Gearbox::saturn_5speed().validate().is_ok());
    }

    /// On a 0.01 km/h grid of cycle speeds (given in km/h, held in m/s), the rule in m/s
    /// shifts exactly where the rule in km/h does, from every gear.
    #[test]
    fn shifts_where_the_km_h_rule_does() {
        let (up, hyst) = (EU_65_2012_UPSHIFT_KMH, ASSUMED_HYSTERESIS_KMH);
        let r = ShiftRule::eu_65_2012();
        let in_kmh = |prev: u8, v: f64| {
            let mut g = prev;
            while g < 5 && v >= up[g as usize - 1] {
                g += 1;
            }
            while g > 1 && v < up[g as usize - 2] - hyst {
                g -= 1;
            }
            g
        };
        for k in 0..=12_000 {
            let kmh = k as f64 / 100.0;
            for prev in 1..=5 {
                assert_eq!(
                    r.by_speed(prev, kmh / 3.6),
                    in_kmh(prev, kmh),
                    "{kmh} km/h from {prev}"
                );
            }
        }
    }
}
