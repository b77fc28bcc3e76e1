//! Case study 1, the single-storage structure (spec (13)): every load on the battery bus,
//! `I_bat = I_loads(U_bat) − I_alt` with `I_loads = I_c + P/U_bat` (loads as currents `I_c`
//! and powers `P` drawn at the bus voltage) and `U_bat = U_oc − R·I_bat`, solved together
//! in closed form ([`crate::battery::BatteryAt::bus_current`]).
//!
//! A [`SingleNet`] is one step prepared at the measured SOC (what all candidate controls
//! share); [`SingleNet::evaluate`] gives every power flow for one alternator current, or the
//! limit it breaks. Strategies, the minimiser and the simulation all go through it, so
//! they all see the same plant.

use crate::battery::{max_power, source_current, stored_current, BatteryAt, BatteryLimits};
use crate::flows::{
    at_alternator_limit, below_regulator_window, check_alternator_rise, check_battery_current,
    check_regulator_window, BusFlows, Infeasible,
};
use crate::start_stop::StartStop;
use crate::step::{
    alternator_to_engine, drivetrain_losses, fuel_rate, fuel_rates, torque_factor, torque_factors,
    LeanShaft, StepView,
};
use crate::table::{Curve, EvenCut, SearchCut};

/// Every flow of one step under one control: the shared [`BusFlows`] (reached through
/// `Deref`, so `flows.t_ice` reads as before) and the state after the step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SingleFlows {
    /// Drivetrain, alternator and battery-bus flows.
    pub bus: BusFlows,
    /// SOC at the end of the step.
    pub soc_next: f64,
    /// Voltages across the polarisation branches at the end of the step, V (0 without).
    pub u_p_next: crate::battery::PolarisationState,
}

crate::flows::bus_flows!(SingleFlows);

#[doc(hidden)]
/// Where the search takes each candidate's torque factor ([`crate::step::torque_factor`])
/// from, for a grid of candidates `I_j = j·I_alt,max/(n−1)` over the whole
/// `[0, I_alt,max]`: a speed-up only (every source gives the bits of
/// [`SingleNet::evaluate`]'s chain), so what it is stays inside this module and
/// [`super::search`].
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct TorqueFactors<'a>(pub(crate) Source<'a>);

#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub(crate) enum Source<'a> {
    /// None: each candidate is evaluated with [`SingleNet::evaluate`]'s arithmetic.
    #[default]
    Map,
    /// Read from a cache of `n` factors, computed before the run.
    Cached(&'a [f64]),
    /// Computed as the search goes, for a grid of this many candidates: the bits of a
    /// cache without one to keep (a controller in the car, where each step is searched
    /// once).
    Computed(usize),
}

impl<'a> TorqueFactors<'a> {
    /// The factors of this step's candidates, computed before the run (one per candidate).
    pub fn cached(factors: &'a [f64]) -> Self {
        TorqueFactors(Source::Cached(factors))
    }

    /// The factors of a `points`-candidate search, computed as it goes.
    pub fn computed(points: usize) -> Self {
        TorqueFactors(Source::Computed(points))
    }
}

/// One step prepared at a measured SOC.
#[derive(Clone, Copy, Debug)]
pub struct SingleNet<'a> {
    /// Step index.
    pub k: usize,
    /// The step and its map cuts.
    pub view: StepView<'a>,
    /// SOC at the start of the step, fraction.
    pub soc: f64,
    /// Battery figures at `soc`.
    pub bat: BatteryAt,
    /// The loads' current part `I_aux + I_eSC`, A.
    pub i_loads: f64,
    /// The loads' power part `P_aux + P_eSC`, W, drawn at the bus voltage.
    pub p_loads: f64,
    /// The battery's capacity and limits.
    pub limits: BatteryLimits,
    /// The lowest battery current at this SOC (static limit or charge acceptance), A.
    pub i_bat_min: f64,
    /// The alternator current of the previous step, A, when a rate limit applies
    /// ([`SingleNet::after`]).
    pub i_alt_prev: Option<f64>,
    inv_omega_alt: f64,
    dt_over_q: f64,
    factors: TorqueFactors<'a>,
}

/// The chain from alternator current to engine torque at one step.
#[derive(Clone, Copy, Debug)]
struct Chain {
    u_bat: f64,
    eta: f64,
    p_alt_e: f64,
    p_alt_m: f64,
    t_alt: f64,
    t_ice: f64,
    p_brake: f64,
}

/// What [`SingleNet::evaluate`]'s limit checks computed on the way.
#[derive(Clone, Copy, Debug)]
struct Checked {
    i_alt: f64,
    i_bat: f64,
    i_stored: f64,
    soc_next: f64,
    c: Chain,
}

impl<'a> SingleNet<'a> {
    /// Step `k` of `view` at SOC `soc` (fraction) of a battery with figures `bat` at that
    /// SOC and `limits`.
    #[inline]
    pub fn new(
        k: usize,
        view: StepView<'a>,
        soc: f64,
        bat: BatteryAt,
        limits: BatteryLimits,
    ) -> Self {
        SingleNet {
            k,
            view,
            soc,
            bat,
            i_loads: view.step.i_loads(),
            p_loads: view.step.p_loads_w(),
            limits,
            i_bat_min: limits.current_min_at(&bat),
            i_alt_prev: None,
            inv_omega_alt: 1.0 / view.step.omega_alt,
            dt_over_q: view.step.dt_s / limits.capacity_as,
            factors: TorqueFactors::default(),
        }
    }

    /// The same step with the search's torque factors from `factors` (used when a search's
    /// grid is theirs).
    #[inline]
    pub fn with_factors(self, factors: TorqueFactors<'a>) -> Self {
        SingleNet { factors, ..self }
    }
}

impl SingleNet<'_> {
    /// This point after a step whose alternator current was `i_prev`, A: with a rate limit
    /// (a finite `alt_step_a`), the alternator current may rise by at most that much. A
    /// fall is free: load-response control ramps the field up, and the field decays within
    /// a step (a full-load demand sheds the alternator at once).
    #[inline]
    pub fn after(self, i_prev: f64) -> Self {
        SingleNet {
            i_alt_prev: self.view.step.alt_step_a.is_finite().then_some(i_prev),
            ..self
        }
    }

    /// The highest alternator current the rate limit allows, `prev + ΔI`, A (+∞ without).
    #[inline]
    pub fn rate_ceiling(&self) -> f64 {
        self.i_alt_prev
            .map_or(f64::INFINITY, |prev| prev + self.view.step.alt_step_a)
    }

    /// Battery capacity Q_bat, A·s.
    #[inline]
    pub fn capacity_as(&self) -> f64 {
        self.limits.capacity_as
    }

    /// The battery current (A) and the resistance it flows through at alternator current
    /// `i_alt`: the bus balance solved with the bus voltage; `None` when the battery cannot
    /// deliver the loads' power.
    #[inline(always)]
    pub fn battery_current(&self, i_alt: f64) -> Option<(f64, f64)> {
        self.bat.bus_current(self.i_loads - i_alt, self.p_loads)
    }

    /// The alternator current at which the battery carries `i_bat` (A): with the bus at
    /// `U(i_bat)`, `I_alt = I_c + P/U − I_bat`; `−∞` where `U ≤ 0` (no such operating point:
    /// the bound never binds).
    #[inline]
    pub fn alt_for_battery(&self, i_bat: f64) -> f64 {
        if self.p_loads == 0.0 {
            return self.i_loads - i_bat;
        }
        let u = self.bat.voltage(i_bat);
        if u > 0.0 {
            self.i_loads + self.p_loads / u - i_bat
        } else {
            f64::NEG_INFINITY
        }
    }

    /// The limit broken when the battery cannot deliver the loads at `i_alt`.
    fn storage_power(&self, i_alt: f64) -> Infeasible {
        let b = self.bat;
        Infeasible::StoragePower {
            p_w: self.p_loads,
            max_w: max_power(b.u_src, b.r_dis, self.i_loads - i_alt),
        }
    }

    /// The electrical-to-mechanical chain for alternator current `i_alt` (assumed within
    /// `[0, I_alt,max]`) and its battery current `i_bat` through `r`: bus voltage, alternator powers and torque, engine
    /// torque and brake power, for [`SingleNet::evaluate`]. The search's [`SingleSearchNet`] repeats this
    /// arithmetic in the same order with the per-step parts done once; a test holds the
    /// two to the same bits.
    #[inline(always)]
    fn chain(&self, i_alt: f64, i_bat: f64, r: f64) -> Chain {
        let u_bat = self.bat.u_src - r * i_bat;
        let eta = self.view.alt_efficiency_or_one(i_alt);
        let a = alternator_to_engine(&self.view, self.inv_omega_alt, i_alt, eta, u_bat);
        Chain {
            u_bat,
            eta,
            p_alt_e: a.p_alt_e,
            p_alt_m: a.p_alt_m,
            t_alt: a.t_alt,
            t_ice: a.t_ice,
            p_brake: a.p_brake,
        }
    }

    /// The torque factors a search of `points` candidates over `[lo, hi]` can use: this
    /// step's when their grid is that one (the whole `[0, I_alt,max]`, as many points),
    /// else none.
    #[inline]
    pub fn factors_for(&self, points: usize, lo: f64, hi: f64) -> TorqueFactors<'_> {
        let whole = lo == 0.0 && hi == self.view.step.i_alt_max;
        TorqueFactors(match self.factors.0 {
            Source::Cached(a) if whole && a.len() == points => Source::Cached(a),
            Source::Computed(n) if whole && n == points => Source::Computed(n),
            _ => Source::Map,
        })
    }

    #[inline(always)]
    fn over_full_load(&self, t_ice: f64) -> bool {
        let tol = 1e-9;
        let max = self.view.step.t_ice_max;
        t_ice > max * (1.0 + tol) + tol
    }

    /// Whether alternator current `i_alt` keeps every limit (the first it breaks if not),
    /// without the flows that [`SingleNet::evaluate`] adds: what [`SingleNet::admissible`]
    /// needs.
    #[inline]
    fn admits(&self, i_alt: f64) -> Result<(), Infeasible> {
        self.checked(i_alt).map(|_| ())
    }

    /// The battery's limits on battery current `i_bat` (A): its static limits and charge
    /// acceptance, then the SOC after the step; the charge stored and that SOC. What a running
    /// and a stopped engine's steps both check.
    #[inline(always)]
    fn battery_limits(&self, i_bat: f64) -> Result<(f64, f64), Infeasible> {
        let b = &self.limits;
        let tol = 1e-9;
        check_battery_current(b, &self.bat, self.soc, i_bat)?;
        let i_stored = b.stored_current(i_bat);
        let soc_next = self.soc - i_stored * self.dt_over_q;
        if soc_next < b.soc_min - tol || soc_next > b.soc_max + tol {
            return Err(Infeasible::Soc {
                soc: soc_next,
                min: b.soc_min,
                max: b.soc_max,
            });
        }
        Ok((i_stored, soc_next))
    }

    /// [`SingleNet::evaluate`]'s limit checks, in its order, with the figures they computed.
    #[inline(always)]
    fn checked(&self, i_alt: f64) -> Result<Checked, Infeasible> {
        let s = self.view.step;
        let tol = 1e-9;
        if !(i_alt >= -tol && i_alt <= s.i_alt_max + tol) {
            return Err(Infeasible::AlternatorCurrent {
                i_a: i_alt,
                max_a: s.i_alt_max,
            });
        }
        let i_alt = i_alt.clamp(0.0, s.i_alt_max);
        check_alternator_rise(s, self.i_alt_prev, i_alt)?;
        let (i_bat, r) = self
            .battery_current(i_alt)
            .ok_or_else(|| self.storage_power(i_alt))?;
        let (i_stored, soc_next) = self.battery_limits(i_bat)?;
        let c = self.chain(i_alt, i_bat, r);
        if self.over_full_load(c.t_ice) {
            return Err(Infeasible::EngineTorque {
                t_nm: c.t_ice,
                max_nm: s.t_ice_max,
            });
        }
        Ok(Checked {
            i_alt,
            i_bat,
            i_stored,
            soc_next,
            c,
        })
    }

    /// All flows for alternator current `i_alt`, or the first limit it breaks.
    #[inline]
    pub fn evaluate(&self, i_alt: f64) -> Result<SingleFlows, Infeasible> {
        let s = self.view.step;
        let Checked {
            i_alt,
            i_bat,
            i_stored,
            soc_next,
            c,
        } = self.checked(i_alt)?;
        let at_limit = at_alternator_limit(
            i_alt,
            s.i_alt_max.min(self.rate_ceiling()),
            c.t_ice,
            s.t_ice_max,
        );
        check_regulator_window(&self.bat, i_alt, c.u_bat, at_limit)?;
        let (p_gb_loss, p_clutch_loss) = drivetrain_losses(s, c.t_ice - self.view.rho * c.t_alt);
        let u_p = self.bat.pol.mean(i_bat);
        let (fuel_rate, cost_rate) = self.view.fuel_and_cost_rates(c.t_ice);
        Ok(SingleFlows {
            bus: BusFlows {
                i_alt,
                i_bat,
                i_stored,
                charge_limit_a: self.bat.charge_limit_a,
                u_oc: self.bat.u_oc,
                u_bat: c.u_bat,
                eta_alt: c.eta,
                p_alt_e: c.p_alt_e,
                p_alt_m: c.p_alt_m,
                t_alt: c.t_alt,
                t_ice: c.t_ice,
                fuel_rate,
                cost_rate,
                emissions: self.view.emission_rates(c.t_ice),
                p_brake: c.p_brake,
                p_gb_loss,
                p_clutch_loss,
                p_bat_loss: self.bat.ohmic(i_bat) * i_bat * i_bat,
                u_p,
                p_pol: u_p * i_bat,
                p_loads: c.u_bat * self.i_loads + self.p_loads,
            },
            soc_next,
            u_p_next: self.bat.pol.end(i_bat),
        })
    }

    /// The bus voltage while the starter draws `ss.crank_current_a` on top of the loads,
    /// V: `U_oc − U_p − R_0·I` with `U_p` the polarisation the step leaves with the engine
    /// off and `I` the loads' `I_c + P/U` plus the starter's ([`crate::start_stop`]).
    /// `None` when the battery cannot deliver it at all.
    #[inline]
    pub fn cranking_voltage(&self, ss: &StartStop) -> Option<f64> {
        let (i_off, _) = self.battery_current(0.0)?;
        let u0 = self.bat.u_oc - self.bat.pol.end_total(i_off);
        let r0 = self.bat.r0_dis;
        let i = source_current(u0, r0, self.i_loads + ss.crank_current_a, self.p_loads)?;
        Some(u0 - r0 * i)
    }

    /// All flows of the step with the engine stopped: no fuel and no alternator, the
    /// battery carrying every load; with `crank`, also the starter's mean current
    /// `I_crank·t_crank/Δt` and the restart fuel `restart_idle_s·ṁ_idle/Δt`, and the
    /// cranking voltage checked against its floor ([`crate::start_stop`]).
    pub fn evaluate_off(&self, ss: &StartStop, crank: bool) -> Result<SingleFlows, Infeasible> {
        let i_crank = ss.mean_crank_current(crank, self.view.step.dt_s);
        let (i_bat, r) = self
            .bat
            .bus_current(self.i_loads + i_crank, self.p_loads)
            .ok_or_else(|| self.storage_power(-i_crank))?;
        let (i_stored, soc_next) = self.battery_limits(i_bat)?;
        if crank {
            ss.check_cranking(self.cranking_voltage(ss), || {
                self.storage_power(-ss.crank_current_a)
            })?;
        }
        let bus = ss.stopped_bus(&self.view, &self.bat, i_bat, r, i_stored, crank, |u_bat| {
            u_bat * (self.i_loads + i_crank) + self.p_loads
        });
        Ok(SingleFlows {
            bus,
            soc_next,
            u_p_next: self.bat.pol.end(i_bat),
        })
    }

    /// The admissible interval `[lo, hi]` of alternator currents: alternator limit, battery
    /// current limits and charge acceptance, SOC limits (a charge stored at η_coul), the
    /// rate limit's ceiling, and
    /// (by bisection, only when it binds) full-load torque.
    #[inline(always)]
    pub fn admissible(&self) -> Result<(f64, f64), Infeasible> {
        let s = self.view.step;
        let b = &self.limits;
        let q_dt = b.capacity_as / s.dt_s;
        let room = b.soc_max - self.soc;
        let charge_room = if room >= 0.0 {
            room * q_dt / b.charge_efficiency
        } else {
            room * q_dt
        };
        let lo = 0f64
            .max(self.alt_for_battery(b.current_max_a))
            .max(self.alt_for_battery((self.soc - b.soc_min) * q_dt));
        let mut hi = s
            .i_alt_max
            .min(self.alt_for_battery(self.i_bat_min))
            .min(self.alt_for_battery(-charge_room))
            .min(self.rate_ceiling());
        if lo > hi {
            // Report the binding limit at the control closest to feasibility.
            return Err(self
                .admits(hi.max(0.0))
                .err()
                .unwrap_or(Infeasible::AlternatorCurrent {
                    i_a: lo,
                    max_a: s.i_alt_max,
                }));
        }
        if let Err(e) = self.admits(hi) {
            let Infeasible::EngineTorque { .. } = e else {
                return Err(e);
            };
            self.admits(lo)?;
            let mut ok = lo;
            for _ in 0..60 {
                let mid = 0.5 * (ok + hi);
                if self.admits(mid).is_ok() {
                    ok = mid;
                } else {
                    hi = mid;
                }
            }
            hi = ok;
        }
        Ok((lo, hi))
    }
}

#[doc(hidden)]
/// A step's plant reduced to what the search's inner loop needs, every per-step quantity
/// computed once: the same arithmetic as [`SingleNet::evaluate`] in the same order (a test
/// holds them to the same bits), laid out so the loop keeps it in registers.
#[derive(Clone, Copy, Debug)]
pub struct SingleSearchNet<C> {
    i_loads: f64,
    p_loads: f64,
    u_alt_map: f64,
    rho_over_omega: f64,
    bat: BatteryAt,
    /// The alternator's limit this step (its maximum or the rate ceiling), A, and the
    /// engine's full load, N·m: where the regulator saturates.
    i_alt_sat: f64,
    t_ice_max: f64,
    charge_efficiency: f64,
    drag_w: f64,
    drag_torque: f64,
    inv_omega_alt: f64,
    omega_alt: f64,
    rho: f64,
    shaft: LeanShaft,
    full_load: f64,
    fuel_cut: bool,
    t_fuel_cut: f64,
    fuel: C,
    eta: C,
}

impl<'a> SingleNet<'a> {
    #[doc(hidden)]
    /// The lean form of this step for the search, on the cost map ([`StepView::cost`]).
    #[inline(always)]
    pub fn lean(&self) -> SingleSearchNet<SearchCut<'a>> {
        self.lean_with(self.view.cost_curve().prepared(), self.view.eta.prepared())
    }

    /// The lean form on [`EvenCut`]s when both maps' axes are evenly spaced: the search's
    /// loops then skip the test of the axis's kind at every look-up.
    #[inline(always)]
    pub fn lean_even(&self) -> Option<SingleSearchNet<EvenCut<'a>>> {
        Some(self.lean_with(
            self.view.cost_curve().prepared().even()?,
            self.view.eta.prepared().even()?,
        ))
    }

    #[inline(always)]
    fn lean_with<C: Curve>(&self, fuel: C, eta: C) -> SingleSearchNet<C> {
        let s = self.view.step;
        let tol = 1e-9;
        SingleSearchNet {
            i_loads: self.i_loads,
            p_loads: self.p_loads,
            u_alt_map: self.view.u_alt_map,
            rho_over_omega: self.view.rho * self.inv_omega_alt,
            bat: self.bat,
            i_alt_sat: s.i_alt_max.min(self.rate_ceiling()),
            t_ice_max: s.t_ice_max,
            charge_efficiency: self.limits.charge_efficiency,
            drag_w: s.p_alt_drag_w,
            drag_torque: self.view.rho * s.p_alt_drag_w * self.inv_omega_alt,
            inv_omega_alt: self.inv_omega_alt,
            omega_alt: s.omega_alt,
            rho: self.view.rho,
            shaft: LeanShaft::of(s),
            full_load: s.t_ice_max * (1.0 + tol) + tol,
            fuel_cut: s.fuel_cut,
            t_fuel_cut: s.t_fuel_cut,
            fuel,
            eta,
        }
    }
}

impl<C: Curve> SingleSearchNet<C> {
    /// `T_ice` for an alternator load `rho_t_alt` at the engine shaft (see
    /// [`crate::step::shaft`]).
    #[inline(always)]
    fn engine_torque(&self, rho_t_alt: f64) -> f64 {
        self.shaft.torque(rho_t_alt)
    }

    /// Alternator efficiency at `i_alt` (1 at `i_alt ≤ 0`, where it is not used).
    #[inline(always)]
    pub fn efficiency(&self, i_alt: f64) -> f64 {
        if i_alt > 0.0 {
            self.eta.at(i_alt)
        } else {
            1.0
        }
    }

    /// [`SingleSearchNet::efficiency`] at each current of `i` into `out`, the same bits.
    #[inline(always)]
    pub fn efficiencies(&self, i: &[f64], out: &mut [f64]) {
        self.eta.at_each(i, out);
        for (o, &i) in out.iter_mut().zip(i) {
            *o = if i > 0.0 { *o } else { 1.0 };
        }
    }

    /// [`SingleSearchNet::factor`] at each current of `i` into `out`, the same bits.
    #[inline(always)]
    pub fn factors(&self, i: &[f64], out: &mut [f64]) {
        torque_factors(&self.eta, self.rho, self.omega_alt, i, out);
    }

    /// The current that moves the stored charge for battery current `i_bat`
    /// ([`BatteryLimits::stored_current`]).
    #[inline(always)]
    fn stored(&self, i_bat: f64) -> f64 {
        stored_current(self.charge_efficiency, i_bat)
    }

    /// The battery current and bus voltage at `i_alt`, and whether the battery can deliver
    /// the loads' power there (when not, the two figures are meaningless): straight-line
    /// code ([`BatteryAt::bus_current_masked`]).
    #[inline(always)]
    fn bus(&self, i_alt: f64) -> (bool, f64, f64) {
        let (solvable, i_bat, r) = self
            .bat
            .bus_current_masked(self.i_loads - i_alt, self.p_loads);
        (solvable, i_bat, self.bat.u_src - r * i_bat)
    }

    /// Engine torque (N·m, before the full-load check; +∞ where the battery cannot deliver
    /// the loads' power) and stored-charge current (A, [`BusFlows::i_stored`]) for
    /// alternator current `i_alt` with efficiency `eta` there.
    #[inline(always)]
    pub fn torque(&self, i_alt: f64, eta: f64) -> (f64, f64) {
        let (solvable, i_bat, u_bat) = self.bus(i_alt);
        let p_alt_m = if i_alt > 0.0 {
            self.drag_w + self.u_alt_map * i_alt / eta + (u_bat - self.u_alt_map) * i_alt
        } else {
            self.drag_w
        };
        let t = self.engine_torque(self.rho * (p_alt_m * self.inv_omega_alt));
        let ok = solvable & self.inside_window(i_alt, u_bat, t);
        Self::unless_unsolvable(ok, t, self.stored(i_bat))
    }

    /// Whether `i_alt` keeps the bus at `u_bat` inside the regulator's window from below,
    /// with the engine at torque `t` ([`crate::flows::check_regulator_window`]).
    #[inline(always)]
    fn inside_window(&self, i_alt: f64, u_bat: f64, t: f64) -> bool {
        let at_limit = at_alternator_limit(i_alt, self.i_alt_sat, t, self.t_ice_max);
        !below_regulator_window(&self.bat, i_alt, u_bat, at_limit)
    }

    /// The torque factor at `i_alt` ([`crate::step::torque_factor`]), from the map.
    #[inline(always)]
    pub fn factor(&self, i_alt: f64) -> f64 {
        torque_factor(&self.eta, self.rho, self.omega_alt, i_alt)
    }

    /// [`SingleSearchNet::torque`] with the alternator's torque factor `a = ρ·I/(η(I)·ω_alt)` at
    /// `i_alt` given (cached or from [`SingleSearchNet::factor`]): `ρ·T_alt = ρ·P_drag/ω + a·U_map +
    /// (ρ/ω)·I·(U_bat − U_map)`.
    #[inline(always)]
    pub fn torque_cached(&self, i_alt: f64, a: f64) -> (f64, f64) {
        let (solvable, i_bat, u_bat) = self.bus(i_alt);
        let t_alt = self.drag_torque
            + a * self.u_alt_map
            + self.rho_over_omega * i_alt * (u_bat - self.u_alt_map);
        let t = self.engine_torque(t_alt);
        let ok = solvable & self.inside_window(i_alt, u_bat, t);
        Self::unless_unsolvable(ok, t, self.stored(i_bat))
    }

    /// `(t, i_stored)`, or `(+∞, 0)` where the battery cannot deliver the loads' power.
    #[inline(always)]
    fn unless_unsolvable(solvable: bool, t: f64, i_stored: f64) -> (f64, f64) {
        if solvable {
            (t, i_stored)
        } else {
            (f64::INFINITY, 0.0)
        }
    }

    /// Cost rate (kg/s) at engine torque `t`, `None` above full load: the rate the search
    /// minimises, on [`StepView::cost`] (the fuel rate when no pollutant is priced).
    #[inline(always)]
    pub fn fuel(&self, t: f64) -> Option<f64> {
        (t <= self.full_load).then(|| fuel_rate(&self.fuel, self.fuel_cut, self.t_fuel_cut, t))
    }

    /// [`SingleSearchNet::fuel`] at each torque of `t` into `out`, +∞ for `None`: the same
    /// bits, a chunk of candidates at once ([`fuel_rates`]).
    #[inline(always)]
    pub fn fuels(&self, t: &[f64], out: &mut [f64]) {
        let (cut, t_cut) = (self.fuel_cut, self.t_fuel_cut);
        fuel_rates(&self.fuel, cut, t_cut, self.full_load, t, out);
    }

    /// Fuel rate (kg/s) and stored-charge current (A, [`BusFlows::i_stored`]) for
    /// alternator current `i_alt` inside the admissible interval; `None` above full load.
    #[inline(always)]
    pub fn fuel_and_charge(&self, i_alt: f64) -> Option<(f64, f64)> {
        let (t, i_bat) = self.torque(i_alt, self.efficiency(i_alt));
        self.fuel(t).map(|m| (m, i_bat))
    }
}

/// Case 1's `H = Q_lhv·ṁ_fuel − λ1·I_stored/Q_bat` of a step's flows, W.
#[inline]
pub fn hamiltonian_single(flows: &SingleFlows, lambda1: f64, lhv: f64, capacity_as: f64) -> f64 {
    crate::hamiltonian::h_single(flows.cost_rate, flows.i_stored, lambda1 / capacity_as, lhv)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::step::Clutch;
    use crate::step::DriveStep;
    use crate::table::{AxisRef, Cut, Uniform};
    use proptest::prelude::*;

    const T_NODES: [f64; 5] = [0.0, 40.0, 80.0, 120.0, 160.0];
    const FUEL: [f64; 5] = [2.0e-4, 6.0e-4, 1.1e-3, 1.7e-3, 2.4e-3];
    const I_NODES: [f64; 4] = [1.0, 41.0, 81.0, 121.0];
    const ETA: [f64; 4] = [0.45, 0.68, 0.64, 0.55];
    const I_UNEVEN: [f64; 4] = [1.0, 20.0, 81.0, 121.0];

    fn limits() -> BatteryLimits {
        BatteryLimits {
            capacity_as: 70.0 * 3600.0,
            soc_min: 0.0,
            soc_max: 1.0,
            current_min_a: -1e4,
            current_max_a: 1e4,
            charge_efficiency: 0.9,
        }
    }

    fn step(clutch: u8, t_ps: f64, omega: f64, loads: f64, fuel_cut: bool) -> DriveStep {
        DriveStep {
            dt_s: 1.0,
            gear: if clutch == 2 { 0 } else { 3 },
            clutch: [Clutch::Closed, Clutch::Slipping, Clutch::Open][clutch as usize],
            omega_ice: omega,
            omega_in: omega,
            omega_alt: 2.5 * omega,
            t_ps,
            eta_gb: 0.95,
            t_ice_min: -15.0,
            t_ice_max: 140.0,
            fuel_cut,
            i_alt_max: 120.0,
            p_alt_drag_w: 150.0,
            i_aux: loads,
            ..DriveStep::default()
        }
    }

    proptest! {
        /// The search's lean form gives the very bits of `evaluate`: same fuel rate, same
        /// stored-charge current, and `None` exactly where full load is exceeded or the
        /// battery cannot deliver the loads' power. On even and uneven axes, with and
        /// without power loads, with and without a polarised battery; the cached torque
        /// factor agrees to rounding.
        #[test]
        fn lean_is_evaluate(
            clutch in 0u8..3,
            t_ps in -60.0f64..150.0,
            omega in 80.0f64..600.0,
            loads in 0.0f64..150.0,
            fuel_cut: bool,
            even: bool,
            i in 0.0f64..120.0,
            p_loads in prop_oneof![Just(0.0), 0.0f64..4000.0, 3.0e3f64..1.0e4],
            u_p0 in prop_oneof![Just(None), (-2.0f64..0.5).prop_map(Some)],
            u_min in prop_oneof![Just(f64::NEG_INFINITY), 11.0f64..14.5],
        ) {
            let s = DriveStep { p_aux_w: p_loads, ..step(clutch, t_ps, omega, loads, fuel_cut) };
            let view = StepView {
                step: &s,
                fuel: Cut { axis: AxisRef { nodes: &T_NODES, uniform: Some(Uniform::new(0.0, 40.0, 5)) }, values: &FUEL },
                cost: None,
                emissions: None,
                eta: Cut {
                    axis: if even {
                        AxisRef { nodes: &I_NODES, uniform: Some(Uniform::new(1.0, 40.0, 4)) }
                    } else {
                        AxisRef { nodes: &I_UNEVEN, uniform: None }
                    },
                    values: &ETA,
                },
                lhv: 42.6e6,
                rho: 2.5,
                u_alt_map: 14.3,
            };
            let bat = BatteryAt::unpolarised(12.7, 0.012, 0.015, 1e4);
            // With a polarisation branch the bus sees another source voltage and resistance.
            let fast = crate::battery::RcBranch { r_charge_ohm: 0.08, r_discharge_ohm: 0.005, tau_s: 5.0 };
            let slow = crate::battery::RcBranch { r_charge_ohm: 0.2, r_discharge_ohm: 0.01, tau_s: 60.0 };
            let pol = crate::battery::Polarisation { branches: [fast, slow] };
            let bat = u_p0.map_or(bat, |u| bat.polarised(&pol, [u, 0.4 * u], 1.0));
            // The regulator's lower edge: a mask in the lean form, a named limit in evaluate.
            let bat = bat.regulated(u_min, f64::INFINITY);
            let p = SingleNet::new(0, view, 0.8, bat, limits());
            let lean = p.lean();
            let got = lean.fuel_and_charge(i);
            // On even axes the search runs the `EvenCut` form: the same bits.
            match p.lean_even() {
                Some(e) => prop_assert_eq!(e.fuel_and_charge(i), got),
                None => prop_assert!(!even),
            }
            match p.evaluate(i) {
                Ok(f) => prop_assert_eq!(got, Some((f.fuel_rate, f.i_stored))),
                Err(Infeasible::EngineTorque { .. } | Infeasible::StoragePower { .. }) => {
                    prop_assert_eq!(got, None)
                }
                Err(Infeasible::RegulatorWindow { i_a, u_v, min_v }) => {
                    prop_assert_eq!(got, None);
                    prop_assert!(i_a > 0.0 && i_a < s.i_alt_max && u_v < min_v);
                }
                Err(e) => prop_assert!(false, "unexpected limit {e}"),
            }
            if i > 0.0 && got.is_some() {
                let a = lean.factor(i);
                prop_assert_eq!(a, view.rho * i / (view.eta.at(i) * s.omega_alt));
                let (t, ib) = lean.torque_cached(i, a);
                let (t_ref, ib_ref) = lean.torque(i, lean.efficiency(i));
                prop_assert_eq!(ib, ib_ref);
                prop_assert!((t - t_ref).abs() <= 1e-12 * (1.0 + t_ref.abs()), "{t} vs {t_ref}");
            }
        }
    }

    fn even_view(s: &DriveStep) -> StepView<'_> {
        StepView {
            step: s,
            fuel: Cut {
                axis: AxisRef {
                    nodes: &T_NODES,
                    uniform: Some(Uniform::new(0.0, 40.0, 5)),
                },
                values: &FUEL,
            },
            cost: None,
            emissions: None,
            eta: Cut {
                axis: AxisRef {
                    nodes: &I_NODES,
                    uniform: Some(Uniform::new(1.0, 40.0, 4)),
                },
                values: &ETA,
            },
            lhv: 42.6e6,
            rho: 2.5,
            u_alt_map: 14.3,
        }
    }

    /// The regulator's lower edge: with the battery at 12.7 V and 50 A of loads, no current
    /// (the regulator de-excited) and a current that holds the bus at or above 12.8 V are
    /// admissible, a current between them is not; the alternator's maximum is, even where
    /// the bus sags below the edge (the regulator saturates). The search never picks a
    /// current in the gap, however cheap it is priced.
    #[test]
    fn regulator_window_from_below() {
        let s = step(0, 40.0, 300.0, 50.0, false);
        let bat = BatteryAt::unpolarised(12.7, 0.012, 0.015, 1e4).regulated(12.8, f64::INFINITY);
        let p = SingleNet::new(0, even_view(&s), 0.8, bat, limits());
        assert!(p.evaluate(0.0).is_ok());
        let Err(Infeasible::RegulatorWindow { u_v, min_v, .. }) = p.evaluate(20.0) else {
            panic!("20 A leaves the bus below 12.8 V");
        };
        assert!(u_v < 12.8 && min_v == 12.8);
        // The bus at 12.8 V: the battery charges at 0.1 V / 15 mΩ.
        let i_min = 50.0 + 0.1 / 0.015;
        assert!(p.evaluate(i_min + 1e-6).is_ok());
        assert!(p.evaluate(i_min - 1e-3).is_err());
        assert_eq!(p.lean().fuel_and_charge(20.0), None);
        // Saturated: an alternator of 30 A cannot hold the bus, and may still deliver all of it.
        let weak = DriveStep {
            i_alt_max: 30.0,
            ..s
        };
        let q = SingleNet::new(0, even_view(&weak), 0.8, bat, limits());
        assert!(q.evaluate(30.0).is_ok());
        assert!(q.evaluate(29.0).is_err());
        // Every grid pick, at any price, lies in {0} ∪ [I_min, I_hi].
        for lambda1 in [-2e7, -1e6, 0.0, 1e6, 2e7] {
            let b = crate::case1::minimise_single(
                &p,
                lambda1,
                &crate::minimiser::SearchGrid::default(),
            )
            .unwrap();
            assert!(
                b.control == 0.0 || b.control >= i_min,
                "λ1 = {lambda1}: {} A",
                b.control
            );
        }
    }

    /// The charge acceptance bounds the admissible currents and `evaluate` names it; the
    /// SOC moves by the stored charge only, `η_coul·I_bat·Δt/Q`, when charging.
    #[test]
    fn charge_acceptance_and_coulombic_efficiency() {
        let s = step(0, 40.0, 300.0, 50.0, true);
        let bat = BatteryAt::unpolarised(12.7, 0.012, 0.015, 24.5);
        let p = SingleNet::new(0, even_view(&s), 0.8, bat, limits());
        let (lo, hi) = p.admissible().unwrap();
        assert_eq!(lo, 0.0);
        assert_eq!(hi, 50.0 + 24.5, "loads plus the accepted charge");
        let f = p.evaluate(hi).unwrap();
        assert_eq!(f.i_bat, -24.5);
        assert_eq!(f.i_stored, 0.9 * -24.5);
        assert_eq!(f.soc_next, 0.8 + 0.9 * 24.5 / (70.0 * 3600.0));
        match p.evaluate(hi + 1.0) {
            Err(Infeasible::ChargeAcceptance { i_a, limit_a, soc }) => {
                assert_eq!((i_a, limit_a, soc), (-25.5, 24.5, 0.8));
            }
            other => panic!("expected the charge acceptance to bind, got {other:?}"),
        }
        // A discharge is taken out whole.
        let f = p.evaluate(10.0).unwrap();
        assert_eq!((f.i_bat, f.i_stored), (40.0, 40.0));
        // Near full charge the SOC ceiling binds through η_coul: (0.95 − 0.9499)·Q/(η·Δt).
        let p = SingleNet::new(0, even_view(&s), 0.94995, bat, limits());
        let mut l = limits();
        l.soc_max = 0.95;
        let p = SingleNet { limits: l, ..p };
        let (_, hi) = p.admissible().unwrap();
        let room = (0.95 - 0.94995) * 70.0 * 3600.0 / 0.9;
        assert!(room < 24.5, "the SOC ceiling binds before the acceptance");
        assert!((hi - (50.0 + room)).abs() < 1e-9, "{hi}");
        assert!((p.evaluate(hi).unwrap().soc_next - 0.95).abs() < 1e-12);
    }

    /// Loads as power: the bus balance holds at the solved voltage, the admissible bounds
    /// land on the battery limits they come from, and the alternator's losses do not
    /// shrink with the bus voltage.
    #[test]
    fn power_loads_are_drawn_at_the_bus_voltage() {
        let s = DriveStep {
            p_aux_w: 750.0,
            p_esc_w: 250.0,
            ..step(0, 40.0, 300.0, 0.0, true)
        };
        let bat = BatteryAt::unpolarised(12.7, 0.006, 0.009, 24.5);
        let p = SingleNet::new(0, even_view(&s), 0.8, bat, limits());
        for i_alt in [0.0, 60.0, 100.0] {
            let f = p.evaluate(i_alt).unwrap_or_else(|e| panic!("{i_alt}: {e}"));
            // I_bat = P/U_bat − I_alt, and the loads draw their 1000 W at U_bat.
            assert!(
                (f.i_bat - (1000.0 / f.u_bat - i_alt)).abs() < 1e-10,
                "{i_alt}"
            );
            assert!((f.p_loads - 1000.0).abs() < 1e-9);
            assert!((f.u_bat - (12.7 - bat.resistance(f.i_bat) * f.i_bat)).abs() < 1e-12);
        }
        let (lo, hi) = p.admissible().unwrap();
        assert_eq!(lo, 0.0);
        assert!(hi < 120.0, "below the alternator's limit");
        let f = p.evaluate(hi).unwrap();
        assert!(
            (f.i_bat + 24.5).abs() < 1e-9,
            "the upper bound is the accepted charge"
        );
        // At U_bat = 13.0 V the alternator's losses are those of the map at 14.3 V:
        // P_m = P_drag + 14.3·I/η + (U_bat − 14.3)·I.
        let f = p.evaluate(100.0).unwrap();
        let eta = p.view.alt_efficiency(100.0);
        let want = s.p_alt_drag_w + 14.3 * 100.0 / eta + (f.u_bat - 14.3) * 100.0;
        assert!((f.p_alt_m - want).abs() < 1e-9);
        assert!(f.p_alt_m - f.p_alt_e > 14.3 * 100.0 * (1.0 / eta - 1.0) - 1e-9);
        // 10 kW of loads is more than a 6 mΩ battery at 12.7 V delivers without help.
        let big = DriveStep {
            p_aux_w: 1.0e4,
            ..s
        };
        let p = SingleNet::new(0, even_view(&big), 0.8, bat, limits());
        assert!(matches!(
            p.evaluate(0.0),
            Err(Infeasible::StoragePower { .. })
        ));
    }
}
