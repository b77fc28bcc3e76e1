//! The battery as the controller sees it: its figures at one SOC, its limits, and its
//! tables on borrowed data (spec (1)(2)).
//!
//! `dSOC/dt = −I_bat / Q_bat` discharging, `−η_coul·I_bat / Q_bat` charging (the charge
//! stored, [`BatteryLimits::stored_current`]), `U_bat = U_oc(SOC) − R_0(SOC)·I_bat − U_p`,
//! with `I_bat > 0` discharging, `R_0 = R_dis` when discharging and `R_chg` when charging.
//! `U_p` is the voltage across the polarisation, two RC branches in series
//! (`dU_j/dt = (R_j·I − U_j)/τ_j`, [`Polarisation`]; absent, `U_p = 0`), integrated exactly
//! over a step of constant current ([`PolarisationStep`]). The charge current is bounded by
//! the battery's charge acceptance at its SOC, `−I_bat ≤ k_acc(SOC)·Q_nom`, and by the
//! regulator's highest bus voltage ([`BatteryAt::regulated`]), whichever binds
//! ([`BatteryAt::charge_limit_a`]).

use crate::table::Table1Ref;

/// One RC branch of the battery's polarisation, in series with `R_0` (spec §2, third
/// revision): `dU/dt = (R_p·I − U)/τ`, `R_p` by the current's direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RcBranch {
    /// `R_p` while charging (`I < 0`), Ω.
    pub r_charge_ohm: f64,
    /// `R_p` while discharging, Ω.
    pub r_discharge_ohm: f64,
    /// Time constant `τ`, s.
    pub tau_s: f64,
}

/// `dis` for a discharge (`i > 0`), else `chg`: the figure of the current's direction.
#[inline(always)]
fn by_direction(i: f64, dis: f64, chg: f64) -> f64 {
    if i > 0.0 {
        dis
    } else {
        chg
    }
}

/// The number of polarisation branches: a fast one (seconds: charge transfer) and a slow
/// one (minutes: diffusion). A branch of zero resistance does nothing.
pub const BRANCHES: usize = 2;

/// The voltages across the polarisation branches, V: the battery's fast state.
pub type PolarisationState = [f64; BRANCHES];

/// The battery's polarisation: [`BRANCHES`] RC branches in series with `R_0`,
/// `U_bat = U_oc − R_0·I − Σ U_j`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Polarisation {
    /// The branches, fast first.
    pub branches: [RcBranch; BRANCHES],
}

/// What one RC branch does over one step of length `Δt` at a constant current `I`, from
/// `U(0) = u0`: exactly,
///
/// `U(Δt) = u0·e + R_p·I·(1 − e)`, `e = e^(−Δt/τ)`, and over the step on average
/// `Ū = u0·g + R_p·I·(1 − g)`, `g = (τ/Δt)·(1 − e)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BranchStep {
    /// `U` at the start of the step, V.
    pub u0: f64,
    /// `e = e^(−Δt/τ)`.
    pub decay: f64,
    /// `g = (τ/Δt)·(1 − e)`, the step-mean of `e^(−t/τ)`.
    pub mean_decay: f64,
    /// `R_p` while charging, Ω.
    pub r_chg: f64,
    /// `R_p` while discharging, Ω.
    pub r_dis: f64,
}

impl BranchStep {
    /// No branch.
    pub const NONE: BranchStep = BranchStep {
        u0: 0.0,
        decay: 1.0,
        mean_decay: 1.0,
        r_chg: 0.0,
        r_dis: 0.0,
    };

    /// Branch `b` over a step of `dt_s` from `u0`, V.
    #[inline]
    pub fn new(b: &RcBranch, u0: f64, dt_s: f64) -> Self {
        let x = dt_s / b.tau_s;
        // 1 − e^(−x), accurate for small steps.
        let rise = -libm::expm1(-x);
        BranchStep {
            u0,
            decay: 1.0 - rise,
            mean_decay: if x > 0.0 { rise / x } else { 1.0 },
            r_chg: b.r_charge_ohm,
            r_dis: b.r_discharge_ohm,
        }
    }

    /// `R_p` for current `i` (discharge > 0), Ω.
    #[inline(always)]
    pub fn resistance(&self, i: f64) -> f64 {
        by_direction(i, self.r_dis, self.r_chg)
    }

    /// `U` at the end of the step at current `i`, V.
    #[inline]
    pub fn end(&self, i: f64) -> f64 {
        self.u0 * self.decay + self.resistance(i) * i * (1.0 - self.decay)
    }

    /// The step-mean `U` at current `i`, V.
    #[inline]
    pub fn mean(&self, i: f64) -> f64 {
        self.u0 * self.mean_decay + self.resistance(i) * i * (1.0 - self.mean_decay)
    }
}

/// What the polarisation does over one step at a constant current: its branches'
/// [`BranchStep`]s. The step-mean terminal voltage is
/// `U_oc − Σ g_j·U_j(0) − (R_0 + Σ R_j·(1 − g_j))·I`: linear in `I`, a source of EMF
/// `U_oc − Σ g_j·U_j(0)` behind `R_0 + Σ R_j·(1 − g_j)`. [`PolarisationStep::NONE`] is the
/// battery without polarisation (`U_p = 0` throughout).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PolarisationStep {
    /// The branches over the step.
    pub branches: [BranchStep; BRANCHES],
}

impl PolarisationStep {
    /// No polarisation.
    pub const NONE: PolarisationStep = PolarisationStep {
        branches: [BranchStep::NONE; BRANCHES],
    };

    /// The polarisation `p` over a step of `dt_s` from `u0` (V, per branch).
    #[inline]
    pub fn new(p: &Polarisation, u0: PolarisationState, dt_s: f64) -> Self {
        let [a, b] = p.branches;
        PolarisationStep {
            branches: [
                BranchStep::new(&a, u0[0], dt_s),
                BranchStep::new(&b, u0[1], dt_s),
            ],
        }
    }

    /// The branches' voltages at the end of the step at current `i`, V.
    #[inline]
    pub fn end(&self, i: f64) -> PolarisationState {
        let [a, b] = self.branches;
        [a.end(i), b.end(i)]
    }

    /// The total `U_p` at the end of the step at current `i`, V.
    #[inline]
    pub fn end_total(&self, i: f64) -> f64 {
        let [a, b] = self.branches;
        a.end(i) + b.end(i)
    }

    /// The step-mean total `U_p` at current `i`, V.
    #[inline]
    pub fn mean(&self, i: f64) -> f64 {
        let [a, b] = self.branches;
        a.mean(i) + b.mean(i)
    }

    /// The total `U_p` at the start of the step, V.
    #[inline]
    pub fn start_total(&self) -> f64 {
        let [a, b] = self.branches;
        a.u0 + b.u0
    }
}

/// The battery's figures at one SOC and polarisation for one step: what every candidate
/// control of a step shares. The bus sees a source of EMF [`BatteryAt::u_src`] behind
/// [`BatteryAt::r_dis`] or [`BatteryAt::r_chg`]: the step-mean terminal voltage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BatteryAt {
    /// U_oc, V: what prices the stored charge.
    pub u_oc: f64,
    /// The source voltage the bus sees over the step, `U_oc − Σ g_j·U_j(0)`, V (`U_oc`
    /// without polarisation).
    pub u_src: f64,
    /// The step's discharge resistance `R_dis + Σ R_j,dis·(1 − g_j)`, Ω (`R_dis` without
    /// polarisation).
    pub r_dis: f64,
    /// The step's charge resistance `R_chg + Σ R_j,chg·(1 − g_j)`, Ω.
    pub r_chg: f64,
    /// The ohmic resistances `R_dis`, `R_chg` alone, Ω: the ohmic loss is `R_0·I²`.
    pub r0_dis: f64,
    /// See [`BatteryAt::r0_dis`].
    pub r0_chg: f64,
    /// The strongest charge current the battery takes at this SOC and polarisation, A
    /// (≥ 0; a charge is `I_bat ≥ −charge_limit_a`): its charge acceptance `k_acc(SOC)·Q_nom`
    /// and, on a regulated bus, what keeps the bus at or below the regulator's top.
    pub charge_limit_a: f64,
    /// The regulator's lowest bus voltage, V (−∞: no lower edge): while the alternator
    /// delivers short of a limit (its maximum, its rate ceiling, the engine's full load), the
    /// step's mean bus voltage stays at or above it ([`BatteryAt::regulated`]).
    pub bus_min_v: f64,
    /// The polarisation branch over the step.
    pub pol: PolarisationStep,
}

impl BatteryAt {
    /// The figures of a battery without polarisation: EMF `u_oc` behind `r_dis` or `r_chg`.
    #[inline]
    pub fn unpolarised(u_oc: f64, r_dis: f64, r_chg: f64, charge_limit_a: f64) -> Self {
        BatteryAt {
            u_oc,
            u_src: u_oc,
            r_dis,
            r_chg,
            r0_dis: r_dis,
            r0_chg: r_chg,
            charge_limit_a,
            bus_min_v: f64::NEG_INFINITY,
            pol: PolarisationStep::NONE,
        }
    }

    /// These figures with the polarisation `p` at `u_p0` (V, per branch) over a step of
    /// `dt_s`. Applied to figures without polarisation.
    #[inline]
    pub fn polarised(self, p: &Polarisation, u_p0: PolarisationState, dt_s: f64) -> Self {
        let pol = PolarisationStep::new(p, u_p0, dt_s);
        let [a, b] = pol.branches;
        let (ga, gb) = (a.mean_decay, b.mean_decay);
        BatteryAt {
            u_src: self.u_oc - (ga * a.u0 + gb * b.u0),
            r_dis: self.r0_dis + (a.r_dis * (1.0 - ga) + b.r_dis * (1.0 - gb)),
            r_chg: self.r0_chg + (a.r_chg * (1.0 - ga) + b.r_chg * (1.0 - gb)),
            pol,
            ..self
        }
    }

    /// These figures on a bus regulated inside `[u_min, u_max]` (V; −∞ and +∞ for no edge).
    /// The lower edge is kept as [`BatteryAt::bus_min_v`], a test on each alternator current
    /// (it makes the admissible set `{0} ∪ [I_min, I_hi]`, not an interval). The upper: the
    /// charge current is also bounded by what keeps the terminal voltage at or below `u_max`
    /// throughout the step.
    /// Under a constant current each branch's voltage moves monotonically towards `R_j·I`;
    /// with every branch charging-polarised or relaxing the same way the voltage's extremes
    /// are at the step's ends, `U(0) = U_oc − Σ U_j(0) − R_chg·I` and
    /// `U(Δt) = U_oc − Σ e_j·U_j(0) − (R_chg + Σ R_j·(1 − e_j))·I`, both linear in `I`. Never
    /// below 0: the bound does not ask for a discharge.
    #[inline]
    pub fn regulated(self, u_min: f64, u_max: f64) -> Self {
        let s = BatteryAt {
            bus_min_v: u_min,
            ..self
        };
        if !u_max.is_finite() {
            return s;
        }
        let [a, b] = self.pol.branches;
        let at_start = (u_max - self.u_oc + (a.u0 + b.u0)) / self.r0_chg;
        let at_end = (u_max - self.u_oc + (a.decay * a.u0 + b.decay * b.u0))
            / (self.r0_chg + (a.r_chg * (1.0 - a.decay) + b.r_chg * (1.0 - b.decay)));
        BatteryAt {
            charge_limit_a: self.charge_limit_a.min(at_start.min(at_end).max(0.0)),
            ..s
        }
    }

    /// Resistance for current `i` (discharge > 0): the step's, polarisation included.
    #[inline]
    pub fn resistance(&self, i: f64) -> f64 {
        by_direction(i, self.r_dis, self.r_chg)
    }

    /// The ohmic resistance `R_0` for current `i`.
    #[inline]
    pub fn ohmic(&self, i: f64) -> f64 {
        by_direction(i, self.r0_dis, self.r0_chg)
    }

    /// Step-mean terminal voltage `U_src − R·I`, V.
    #[inline]
    pub fn voltage(&self, i: f64) -> f64 {
        self.u_src - self.resistance(i) * i
    }

    /// Terminal voltage at the end of the step, `U_oc − R_0·I − U_p(Δt)`, V.
    #[inline]
    pub fn end_voltage(&self, i: f64) -> f64 {
        self.u_oc - self.ohmic(i) * i - self.pol.end_total(i)
    }

    /// Terminal voltage at the start of the step, `U_oc − R_0·I − U_p(0)`, V.
    #[inline]
    pub fn start_voltage(&self, i: f64) -> f64 {
        self.u_oc - self.ohmic(i) * i - self.pol.start_total()
    }

    /// The battery current (A, discharge > 0) and the resistance it flows through when the
    /// bus draws `k + p/U_bat` ([`source_current`]): `k` the net current part (A, loads
    /// less generation), `p` the power part (W, ≥ 0). The sign of the current is that of
    /// `k·U_src + p`, so one root is taken, with R_dis or R_chg. `None`: the battery cannot
    /// deliver that power.
    #[inline(always)]
    pub fn bus_current(&self, k: f64, p: f64) -> Option<(f64, f64)> {
        let r = if k * self.u_src + p > 0.0 {
            self.r_dis
        } else {
            self.r_chg
        };
        source_current(self.u_src, r, k, p).map(|i| (i, r))
    }

    /// [`BatteryAt::bus_current`] in straight-line code, its two outcomes as a mask:
    /// `(solvable, I_bat, R)`, the same bits where it gives `Some`, the two figures
    /// meaningless where it gives `None`. What the searches' candidate loops run, so that
    /// they can run in vector lanes.
    #[inline(always)]
    pub fn bus_current_masked(&self, k: f64, p: f64) -> (bool, f64, f64) {
        let r = if k * self.u_src + p > 0.0 {
            self.r_dis
        } else {
            self.r_chg
        };
        // `source_current`'s arithmetic.
        let a = self.u_src - k * r;
        let d = a * a - 4.0 * r * p;
        let den = (self.u_src + k * r) + crate::float::sqrt(d);
        let solvable = p == 0.0 || (d >= 0.0 && den > 0.0);
        let i = if p == 0.0 {
            k
        } else {
            2.0 * (k * self.u_src + p) / den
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
    /// Static charge acceptance `k_acc(SOC)`, A per Ah of capacity, that is per hour
    /// (`None`: no static cap, the charge bounded by the current limit and, on a regulated
    /// bus, the regulator).
    pub acceptance: Option<Table1Ref<'a>>,
    /// Capacity Q_nom the acceptance is per, A·s (as [`BatteryLimits::capacity_as`]).
    pub capacity_as: f64,
}

impl BatteryRef<'_> {
    /// The figures at `soc` (fraction), without polarisation.
    #[inline]
    pub fn at(&self, soc: f64) -> BatteryAt {
        BatteryAt::unpolarised(
            self.ocv.eval(soc),
            self.r_dis.eval(soc),
            self.r_chg.eval(soc),
            self.acceptance
                .map_or(f64::INFINITY, |a| a.eval(soc) * (self.capacity_as / 3600.0)),
        )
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
        let b = BatteryAt::unpolarised(12.7, 0.006, 0.009, 30.0);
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
            let b = BatteryAt::unpolarised(u_oc, r_dis, r_chg, 30.0);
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

    const FAST: RcBranch = RcBranch {
        r_charge_ohm: 0.08,
        r_discharge_ohm: 0.005,
        tau_s: 5.0,
    };
    const POL: Polarisation = Polarisation {
        branches: [
            FAST,
            RcBranch {
                r_charge_ohm: 0.2,
                r_discharge_ohm: 0.01,
                tau_s: 60.0,
            },
        ],
    };

    /// Each branch's voltage over a step is the RC branch's exact solution: the end value
    /// equals many short steps chained, and the mean equals the fine average; without
    /// polarisation both are 0.
    #[test]
    fn the_polarisation_step_is_the_exact_solution() {
        for (u0, i, dt) in [
            ([0.0, 0.0], -20.0, 1.0),
            ([-1.2, -0.4], -5.0, 1.0),
            ([-1.5, -0.9], 30.0, 2.0),
            ([0.3, 0.1], 0.0, 0.5),
        ] {
            let step = PolarisationStep::new(&POL, u0, dt);
            let n = 20_000;
            let (mut u, mut sum) = (u0, 0.0);
            for _ in 0..n {
                let s = PolarisationStep::new(&POL, u, dt / n as f64);
                sum += s.mean(i);
                u = s.end(i);
            }
            for j in 0..BRANCHES {
                assert!(
                    (step.end(i)[j] - u[j]).abs() < 1e-10,
                    "{u0:?} {i}: branch {j}"
                );
                // The ODE's solution at Δt, written out.
                let b = POL.branches[j];
                let rp = if i > 0.0 {
                    b.r_discharge_ohm
                } else {
                    b.r_charge_ohm
                };
                let exact = rp * i + (u0[j] - rp * i) * (-dt / b.tau_s).exp();
                assert!((step.end(i)[j] - exact).abs() < 1e-14);
            }
            assert!((step.mean(i) - sum / n as f64).abs() < 1e-9, "{u0:?} {i}");
            assert_eq!(step.end_total(i), step.end(i)[0] + step.end(i)[1]);
        }
        let none = PolarisationStep::NONE;
        assert_eq!((none.end(-40.0), none.mean(25.0)), ([0.0, 0.0], 0.0));
    }

    /// The polarised figures give the step-mean terminal voltage `U_oc − R_0·I − Ū_p` and
    /// leave the unpolarised bits alone; the regulated charge limit puts the step's highest
    /// voltage exactly at the regulator's top.
    #[test]
    fn polarised_figures_and_the_regulated_charge_limit() {
        let raw = BatteryAt::unpolarised(12.7, 0.0054, 0.0057, f64::INFINITY);
        let unreg = raw.regulated(f64::NEG_INFINITY, f64::INFINITY);
        assert_eq!(unreg, raw, "no regulator, no change");
        let u0 = [-0.9, -0.3];
        let b = raw.polarised(&POL, u0, 1.0);
        for i in [-60.0, -10.0, 0.0, 15.0, 80.0] {
            let mean = 12.7 - raw.resistance(i) * i - b.pol.mean(i);
            assert!((b.voltage(i) - mean).abs() < 1e-12, "{i}");
        }
        assert_eq!(b.pol, PolarisationStep::new(&POL, u0, 1.0));
        let reg = b.regulated(f64::NEG_INFINITY, 14.8);
        let limit = reg.charge_limit_a;
        assert!(limit < 100.0, "the regulator binds: {limit} A");
        let top = |i: f64| reg.start_voltage(i).max(reg.end_voltage(i));
        assert!((top(-limit) - 14.8).abs() < 1e-12, "{}", top(-limit));
        assert!(top(-limit - 0.01) > 14.8);
        // A bus already at the top takes no charge, and is not asked to discharge.
        let full = raw
            .polarised(&POL, [-1.6, -0.6], 1.0)
            .regulated(f64::NEG_INFINITY, 14.8);
        assert_eq!(full.charge_limit_a, 0.0);
        // Zero resistances are the plain battery, bit for bit.
        let inert = Polarisation {
            branches: [RcBranch {
                r_charge_ohm: 0.0,
                r_discharge_ohm: 0.0,
                tau_s: 5.0,
            }; BRANCHES],
        };
        let z = raw.polarised(&inert, [0.0, 0.0], 1.0);
        assert_eq!(
            (z.u_src, z.r_dis, z.r_chg),
            (raw.u_src, raw.r_dis, raw.r_chg)
        );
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
        let at = |limit| BatteryAt::unpolarised(12.7, 0.01, 0.01, limit);
        assert_eq!(l.current_min_at(&at(30.0)), -30.0, "acceptance binds");
        assert_eq!(
            l.current_min_at(&at(300.0)),
            -100.0,
            "the static limit binds"
        );
    }
}
