//! The battery as the controller sees it: its figures at one SOC, its limits, and its
//! tables on borrowed data (spec (1)(2)).
//!
//! `dSOC/dt = −I_bat / Q_bat` discharging, `−η_coul·I_bat / Q_bat` charging (the charge
//! stored, [`BatteryLimits::stored_current`]), `U_bat = U_oc(SOC) − R(SOC)·I_bat`, with
//! `I_bat > 0` discharging, `R = R_dis` when discharging and `R_chg` when charging. The
//! charge current is bounded by the battery's charge acceptance at its SOC,
//! `−I_bat ≤ k_acc(SOC)·Q_nom` ([`BatteryAt::charge_limit_a`]).

use crate::table::Table1Ref;

/// The battery's figures at one SOC: what every candidate control of a step shares.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BatteryAt {
    /// U_oc, V.
    pub u_oc: f64,
    /// R_dis, Ω.
    pub r_dis: f64,
    /// R_chg, Ω.
    pub r_chg: f64,
    /// The strongest charge current the battery accepts at this SOC, `k_acc(SOC)·Q_nom`,
    /// A (≥ 0; a charge is `I_bat ≥ −charge_limit_a`).
    pub charge_limit_a: f64,
}

impl BatteryAt {
    /// Resistance for current `i` (discharge > 0).
    #[inline]
    pub fn resistance(&self, i: f64) -> f64 {
        if i > 0.0 {
            self.r_dis
        } else {
            self.r_chg
        }
    }

    /// Terminal voltage `U_oc − R·I`, V.
    #[inline]
    pub fn voltage(&self, i: f64) -> f64 {
        self.u_oc - self.resistance(i) * i
    }

    /// The battery current (A, discharge > 0) and the resistance it flows through when the
    /// bus draws `k + p/U_bat` ([`source_current`]): `k` the net current part (A, loads
    /// less generation), `p` the power part (W, ≥ 0). The sign of the current is that of
    /// `k·U_oc + p`, so one root is taken, with R_dis or R_chg. `None`: the battery cannot
    /// deliver that power.
    #[inline(always)]
    pub fn bus_current(&self, k: f64, p: f64) -> Option<(f64, f64)> {
        let r = if k * self.u_oc + p > 0.0 {
            self.r_dis
        } else {
            self.r_chg
        };
        source_current(self.u_oc, r, k, p).map(|i| (i, r))
    }

    /// [`BatteryAt::bus_current`] in straight-line code, its two outcomes as a mask:
    /// `(solvable, I_bat, R)`, the same bits where it gives `Some`, the two figures
    /// meaningless where it gives `None`. What the searches' candidate loops run, so that
    /// they can run in vector lanes.
    #[inline(always)]
    pub fn bus_current_masked(&self, k: f64, p: f64) -> (bool, f64, f64) {
        let r = if k * self.u_oc + p > 0.0 {
            self.r_dis
        } else {
            self.r_chg
        };
        // `source_current`'s arithmetic.
        let a = self.u_oc - k * r;
        let d = a * a - 4.0 * r * p;
        let den = (self.u_oc + k * r) + crate::float::sqrt(d);
        let solvable = p == 0.0 || (d >= 0.0 && den > 0.0);
        let i = if p == 0.0 {
            k
        } else {
            2.0 * (k * self.u_oc + p) / den
        };
        (solvable, i, r)
    }
}

/// The current that moves the stored charge for battery current `i_bat` at coulombic
/// efficiency `eta`, A: `i_bat` discharging, `eta·i_bat` charging.
#[inline(always)]
pub fn stored_current(eta: f64, i_bat: f64) -> f64 {
    if i_bat < 0.0 {
        eta * i_bat
    } else {
        i_bat
    }
}

/// The most power a source of EMF `u0` (V) behind `r` (Ω) can add to a bus whose net
/// current part is `k` (A), W: where [`source_current`]'s discriminant vanishes,
/// `(u0 − k·r)²/(4·r)`.
#[inline]
pub fn max_power(u0: f64, r: f64, k: f64) -> f64 {
    let a = u0 - k * r;
    a * a / (4.0 * r)
}

/// The current `I` a source of EMF `u0` (V) behind resistance `r` (Ω) delivers to a bus
/// that draws `I = k + p/U` at its voltage `U = u0 − r·I`: the root of
/// `r·I² − (u0 + k·r)·I + (k·u0 + p) = 0` on the source's side of its maximum power,
///
/// `I = 2·(k·u0 + p) / ((u0 + k·r) + √((u0 − k·r)² − 4·r·p))`
///
/// (the product form, accurate for small `r` and exact at `r = 0`), A. With `p = 0` it is
/// `k`, bit for bit. `None` when `p` exceeds what the source can deliver
/// (`(u0 − k·r)² < 4·r·p`).
#[inline(always)]
pub fn source_current(u0: f64, r: f64, k: f64, p: f64) -> Option<f64> {
    if p == 0.0 {
        return Some(k);
    }
    let a = u0 - k * r;
    let d = a * a - 4.0 * r * p;
    let den = (u0 + k * r) + crate::float::sqrt(d);
    (d >= 0.0 && den > 0.0).then(|| 2.0 * (k * u0 + p) / den)
}

/// The battery's capacity and limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BatteryLimits {
    /// Capacity Q_bat, A·s.
    pub capacity_as: f64,
    /// Lowest SOC allowed, fraction.
    pub soc_min: f64,
    /// Highest SOC allowed, fraction.
    pub soc_max: f64,
    /// Lowest current (strongest charge, negative), A.
    pub current_min_a: f64,
    /// Highest current (strongest discharge), A.
    pub current_max_a: f64,
    /// Coulombic efficiency of charging η_coul (0, 1]: the share of a charge current
    /// that is stored.
    pub charge_efficiency: f64,
}

impl BatteryLimits {
    /// The current that moves the stored charge, A: `I_bat` discharging, `η_coul·I_bat`
    /// charging, so `dSOC/dt = −stored_current/Q_bat`.
    #[inline(always)]
    pub fn stored_current(&self, i_bat: f64) -> f64 {
        stored_current(self.charge_efficiency, i_bat)
    }

    /// The lowest battery current (strongest charge, negative) at figures `bat`: the
    /// static limit or the charge acceptance, whichever binds, A.
    #[inline(always)]
    pub fn current_min_at(&self, bat: &BatteryAt) -> f64 {
        self.current_min_a.max(-bat.charge_limit_a)
    }
}

/// A battery's tables on borrowed data.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BatteryRef<'a> {
    /// `U_oc(SOC)`, V.
    pub ocv: Table1Ref<'a>,
    /// `R_dis(SOC)`, Ω.
    pub r_dis: Table1Ref<'a>,
    /// `R_chg(SOC)`, Ω.
    pub r_chg: Table1Ref<'a>,
    /// Charge acceptance `k_acc(SOC)`, A per Ah of capacity.
    pub acceptance: Table1Ref<'a>,
    /// Capacity Q_nom the acceptance is per, Ah.
    pub capacity_ah: f64,
}

impl BatteryRef<'_> {
    /// The figures at `soc` (fraction).
    #[inline]
    pub fn at(&self, soc: f64) -> BatteryAt {
        BatteryAt {
            u_oc: self.ocv.eval(soc),
            r_dis: self.r_dis.eval(soc),
            r_chg: self.r_chg.eval(soc),
            charge_limit_a: self.acceptance.eval(soc) * self.capacity_ah,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bus current solves `I = k + p/(u0 − r·I)` on the stable branch, reduces to `k`
    /// without a power part and to `k + p/u0` without resistance, and has no root past
    /// the source's maximum power.
    #[test]
    fn the_bus_current_solves_its_balance() {
        for (u0, r, k, p) in [
            (12.7, 0.006, 10.0, 750.0),
            (12.7, 0.006, -80.0, 750.0),
            (12.7, 0.006, -80.0, 2750.0),
            (15.0, 0.0031, -40.0, 2000.0),
            (12.7, 0.02, 0.0, 1000.0),
        ] {
            let i = source_current(u0, r, k, p).unwrap();
            let u = u0 - r * i;
            assert!(
                (i - (k + p / u)).abs() < 1e-12 * (1.0 + i.abs()),
                "{u0} {r} {k} {p}"
            );
            // The stable branch: above half the EMF.
            assert!(u > 0.5 * u0);
        }
        assert_eq!(source_current(12.7, 0.006, 13.25, 0.0), Some(13.25));
        assert_eq!(
            source_current(12.5, 0.0, 3.0, 250.0),
            Some(3.0 + 250.0 / 12.5)
        );
        assert!(source_current(12.0, 0.01, 0.0, 12.0 * 12.0 / 0.04 * 1.001).is_none());
        let b = BatteryAt {
            u_oc: 12.7,
            r_dis: 0.006,
            r_chg: 0.009,
            charge_limit_a: 30.0,
        };
        let (i, r) = b.bus_current(-100.0, 750.0).unwrap();
        assert!(i < 0.0 && r == 0.009, "a net charge flows through R_chg");
        let (i, r) = b.bus_current(-50.0, 750.0).unwrap();
        assert!(
            i > 0.0 && r == 0.006,
            "750 W at 12.7 V needs 59 A: a discharge"
        );
    }

    proptest::proptest! {
        /// The masked bus solve is `bus_current` bit for bit where that has a root, and
        /// says unsolvable exactly where it has none; with and without a power part, on
        /// both sides of the maximum power.
        #[test]
        fn the_masked_bus_current_is_bus_current(
            u_oc in 10.0f64..16.0,
            r_dis in 0.0f64..0.05,
            r_chg in 0.0f64..0.05,
            k in -200.0f64..200.0,
            p in proptest::prop_oneof![proptest::strategy::Just(0.0), 0.0f64..5000.0, 1.0e3f64..1.0e5],
        ) {
            let b = BatteryAt { u_oc, r_dis, r_chg, charge_limit_a: 30.0 };
            let (ok, i, r) = b.bus_current_masked(k, p);
            match b.bus_current(k, p) {
                Some((i_ref, r_ref)) => {
                    proptest::prop_assert!(ok);
                    proptest::prop_assert_eq!((i.to_bits(), r.to_bits()), (i_ref.to_bits(), r_ref.to_bits()));
                }
                None => proptest::prop_assert!(!ok),
            }
        }
    }

    #[test]
    fn stored_charge_and_the_binding_charge_limit() {
        let l = BatteryLimits {
            capacity_as: 3600.0,
            soc_min: 0.0,
            soc_max: 1.0,
            current_min_a: -100.0,
            current_max_a: 100.0,
            charge_efficiency: 0.9,
        };
        assert_eq!(l.stored_current(10.0), 10.0, "a discharge is all taken out");
        assert_eq!(
            l.stored_current(-10.0),
            -9.0,
            "a charge is stored at η_coul"
        );
        let at = |limit| BatteryAt {
            u_oc: 12.7,
            r_dis: 0.01,
            r_chg: 0.01,
            charge_limit_a: limit,
        };
        assert_eq!(l.current_min_at(&at(30.0)), -30.0, "acceptance binds");
        assert_eq!(
            l.current_min_at(&at(300.0)),
            -100.0,
            "the static limit binds"
        );
    }
}
