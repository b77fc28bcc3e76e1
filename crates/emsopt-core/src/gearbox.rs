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
/// upshift speed, downshift while it is below the current gear's upshift speed less the
/// hysteresis. Then: upshift while the engine would exceed its highest speed; downshift
/// while it would run below `min_engine_speed_rpm` with the clutch closed; and downshift
/// under load while the engaged gear cannot deliver the demanded torque. At standstill the
/// gearbox is in neutral; in gear 1 below idle speed the clutch slips (traction) or opens.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ShiftRule {
    /// Upshift speed from gear k to k+1, km/h (one per gear but the top one).
    pub upshift_kmh: Vec<f64>,
    /// Downshift happens this far below the upshift speed, km/h.
    pub hysteresis_kmh: f64,
    /// Lowest engine speed with the clutch closed in gears ≥ 2, rpm.
    pub min_engine_speed_rpm: f64,
}

impl ShiftRule {
    /// EU 65/2012 Annex I §4.2 standard upshift speeds 15/35/50/70 km/h, a 5 km/h
    /// hysteresis and 1000 rpm lowest engine speed in gear (both assumptions).
    pub fn eu_65_2012() -> Self {
        ShiftRule {
            upshift_kmh: vec![15.0, 35.0, 50.0, 70.0],
            hysteresis_kmh: 5.0,
            min_engine_speed_rpm: 1000.0,
        }
    }

    /// Checks the rule against a gearbox.
    pub fn validate(&self, gears: u8) -> Result<()> {
        if self.upshift_kmh.len() + 1 != gears as usize {
            return Err(Error::Parameter {
                name: "upshift_kmh".into(),
                value: self.upshift_kmh.len() as f64,
                problem: format!("a {gears}-speed gearbox needs {} upshift speeds", gears - 1),
            });
        }
        for (i, &v) in self.upshift_kmh.iter().enumerate() {
            if !(v.is_finite() && v > 0.0) || (i > 0 && v <= self.upshift_kmh[i - 1]) {
                return Err(Error::Parameter {
                    name: format!("upshift_kmh[{i}]"),
                    value: v,
                    problem: "upshift speeds must be positive and increasing".into(),
                });
            }
        }
        if !(self.hysteresis_kmh.is_finite() && self.hysteresis_kmh >= 0.0) {
            return Err(Error::Parameter {
                name: "hysteresis_kmh".into(),
                value: self.hysteresis_kmh,
                problem: "must be ≥ 0".into(),
            });
        }
        if !(self.min_engine_speed_rpm.is_finite() && self.min_engine_speed_rpm >= 0.0) {
            return Err(Error::Parameter {
                name: "min_engine_speed_rpm".into(),
                value: self.min_engine_speed_rpm,
                problem: "must be ≥ 0".into(),
            });
        }
        Ok(())
    }

    /// Gear chosen by speed alone from `prev` (≥ 1) at `v_kmh`.
    pub fn by_speed(&self, prev: u8, v_kmh: f64) -> u8 {
        let top = self.upshift_kmh.len() as u8 + 1;
        let mut g = prev.clamp(1, top);
        while g < top && v_kmh >= self.upshift_kmh[g as usize - 1] {
            g += 1;
        }
        while g > 1 && v_kmh < self.upshift_kmh[g as usize - 2] - self.hysteresis_kmh {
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
        assert_eq!(r.by_speed(1, 14.9), 1);
        assert_eq!(r.by_speed(1, 15.0), 2);
        assert_eq!(r.by_speed(2, 12.0), 2);
        assert_eq!(r.by_speed(2, 9.9), 1);
        assert_eq!(r.by_speed(1, 80.0), 5);
        assert_eq!(r.by_speed(5, 20.0), 2);
        assert!(r.validate(5).is_ok());
        assert!(r.validate(6).is_err());
        assert!(Gearbox::saturn_5speed().validate().is_ok());
    }
}
