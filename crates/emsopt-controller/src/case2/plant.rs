//! Case study 2, the dual-storage structure (spec (14)(15)): the supercapacitor feeds the
//! eSC alone and is charged only through the one-way DC/DC from the battery bus,
//!
//! `I_sc = I_eSC − I_DC,o`,  `I_bat = I_aux + I_DC,i − I_alt`,  `I_DC,i = P_DC,i / U_bat`,
//!
//! with `P_DC,i = U_sc·I_DC,o / η_DC + R_DC·I_DC,o²`. Each load has a current part and a
//! power part drawn at its bus voltage (`I_eSC = I_c + P_eSC/U_sc`, `I_aux = I_c +
//! P_aux/U_bat`), so each bus is solved with its voltage in closed form
//! ([`source_current`]): the battery bus, `I_bat = k + (P_aux + P_DC,i)/U_bat` with
//! `U_bat = U_oc − R·I_bat` and `k = I_aux,c − I_alt`; the supercapacitor's terminals, at
//! the mid-step voltage `U_sc = U_c − (R_sc + Δt/(2C))·I_sc` ([`crate::supercap`]). No real
//! root: that store cannot deliver that power. The supercapacitor stays above the battery:
//! `U_c` after the step is at least the highest bus voltage the step allows plus a margin
//! ([`DualNet::u_c_floor`]), a bound independent of the controls and so part of the DC/DC
//! range. Controls: `[I_alt, I_DC,o]`.

use crate::battery::{max_power, source_current, stored_current, BatteryAt, BatteryLimits};
use crate::flows::{
    at_alternator_limit, below_regulator_window, check_alternator_rise, check_battery_current,
    check_regulator_window, BusFlows, Infeasible,
};
use crate::hamiltonian::Costates;
use crate::minimiser::{Linspace, MAX_AXIS_POINTS};
use crate::start_stop::StartStop;
use crate::step::{
    alternator_to_engine, drivetrain_losses, fuel_rate, fuel_rates, DriveStep, LeanShaft, StepView,
};
use crate::supercap::{Dcdc, Supercap};
use crate::table::{Curve, EvenCut, SearchCut};

/// Every flow of one step under one control pair: the shared bus flows (through `Deref`;
/// loads include the eSC at the supercapacitor) and the DC/DC and supercapacitor side.
/// SI units; powers in W.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DualFlows {
    /// Drivetrain, alternator and battery-bus flows.
    pub bus: BusFlows,
    /// DC/DC output current, A.
    pub i_dc_out: f64,
    /// DC/DC input current at the battery bus, A.
    pub i_dc_in: f64,
    /// DC/DC input power, W.
    pub p_dc_in: f64,
    /// DC/DC output power, W.
    pub p_dc_out: f64,
    /// Supercapacitor current (discharge > 0), A.
    pub i_sc: f64,
    /// Supercapacitor voltage U_c at the start of the step, V.
    pub u_c: f64,
    /// Supercapacitor terminal voltage, V.
    pub u_sc: f64,
    /// Supercapacitor ohmic loss.
    pub p_sc_loss: f64,
    /// SOC at the end of the step.
    pub soc_next: f64,
    /// U_c at the end of the step, V.
    pub u_c_next: f64,
    /// Voltages across the battery's polarisation branches at the end of the step, V (0
    /// without).
    pub u_p_next: crate::battery::PolarisationState,
}

crate::flows::bus_flows!(DualFlows);

/// One step prepared at measured SOC and U_c.
#[derive(Clone, Copy, Debug)]
pub struct DualNet<'a> {
    /// Step index.
    pub k: usize,
    /// The step and its map cuts.
    pub view: StepView<'a>,
    /// SOC at the start, fraction.
    pub soc: f64,
    /// U_c at the start, V.
    pub u_c: f64,
    /// Battery figures at `soc`.
    pub bat: BatteryAt,
    /// The battery's capacity and limits.
    pub limits: BatteryLimits,
    /// The supercapacitor.
    pub supercap: &'a Supercap,
    /// The DC/DC converter.
    pub dcdc: &'a Dcdc,
    /// The lowest U_c allowed after the step, V: the hard limit, or the highest bus voltage
    /// of the step plus the margin, whichever is higher.
    pub u_c_floor: f64,
    /// The alternator current of the previous step, A, when a rate limit applies
    /// ([`DualNet::after`]).
    pub i_alt_prev: Option<f64>,
    /// The resistance the supercapacitor's terminals see over the step, `R_sc + Δt/(2·C)`
    /// (the mid-step voltage), Ω.
    r_sc_step: f64,
    inv_omega_alt: f64,
}

/// The supercapacitor side for one DC/DC current: independent of the alternator.
#[derive(Clone, Copy, Debug, Default)]
pub struct ScSide {
    /// DC/DC output current, A.
    pub i_dc: f64,
    /// Supercapacitor current, A.
    pub i_sc: f64,
    /// Terminal voltage, V.
    pub u_sc: f64,
    /// DC/DC input power, W.
    pub p_dc_in: f64,
    /// U_c after the step, V.
    pub u_c_next: f64,
}

/// The battery and engine side for one control pair.
#[derive(Clone, Copy, Debug)]
pub struct BatSide {
    /// Battery current, A.
    pub i_bat: f64,
    /// Resistance used, Ω.
    pub r: f64,
    /// Bus voltage, V.
    pub u_bat: f64,
    /// Alternator efficiency.
    pub eta: f64,
    /// Alternator electrical power, W.
    pub p_alt_e: f64,
    /// Alternator mechanical power, W.
    pub p_alt_m: f64,
    /// Alternator torque, N·m.
    pub t_alt: f64,
    /// Engine torque, N·m.
    pub t_ice: f64,
    /// Brake power, W.
    pub p_brake: f64,
}

impl<'a> DualNet<'a> {
    /// Step `k` of `view` at SOC `soc` (fraction) and supercapacitor voltage `u_c` (V),
    /// with the battery's figures `bat` at that SOC and its `limits`.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn new(
        k: usize,
        view: StepView<'a>,
        soc: f64,
        u_c: f64,
        bat: BatteryAt,
        limits: BatteryLimits,
        supercap: &'a Supercap,
        dcdc: &'a Dcdc,
    ) -> Self {
        DualNet {
            k,
            view,
            soc,
            u_c,
            bat,
            limits,
            supercap,
            dcdc,
            u_c_floor: supercap
                .hard_min_v
                .max(highest_bus_voltage(view.step, &bat, &limits) + supercap.battery_margin_v),
            i_alt_prev: None,
            r_sc_step: supercap.resistance_ohm + 0.5 * view.step.dt_s / supercap.capacitance_f,
            inv_omega_alt: 1.0 / view.step.omega_alt,
        }
    }
}

/// The highest battery terminal voltage step `s` allows at figures `bat`, V: `U_oc` plus
/// the charge resistance's rise at the strongest charge current possible, the accepted
/// charge or what the alternator makes beyond the auxiliary load's current part, whichever
/// is lower.
#[inline]
pub fn highest_bus_voltage(s: &DriveStep, bat: &BatteryAt, limits: &BatteryLimits) -> f64 {
    let charge = (-limits.current_min_at(bat))
        .min(s.i_alt_max - s.i_aux)
        .max(0.0);
    bat.end_voltage(-charge)
}

impl<'a> DualNet<'a> {
    /// This point after a step whose alternator current was `i_prev`, A (see
    /// [`crate::case1::SingleNet::after`]).
    #[inline]
    pub fn after(self, i_prev: f64) -> Self {
        DualNet {
            i_alt_prev: self.view.step.alt_step_a.is_finite().then_some(i_prev),
            ..self
        }
    }

    /// The alternator currents the step allows, `[0, I_alt,max]` below the rate limit's
    /// ceiling `prev + ΔI` (a fall is free), A.
    #[inline]
    pub fn alt_range(&self) -> (f64, f64) {
        let s = self.view.step;
        match self.i_alt_prev {
            Some(prev) => (0.0, (prev + s.alt_step_a).min(s.i_alt_max)),
            None => (0.0, s.i_alt_max),
        }
    }

    /// The supercapacitor side for DC/DC output current `i_dc`: `U_c` moves by
    /// `−I_sc·Δt/C`, the terminals see the mid-step voltage less the ohmic drop,
    /// `U_sc = U_c − (R_sc + Δt/(2C))·I_sc`, and the eSC draws `I_c + P_eSC/U_sc`. `None`
    /// when the supercapacitor cannot deliver the eSC's power.
    #[inline(always)]
    pub fn sc_side(&self, i_dc: f64) -> Option<ScSide> {
        let s = self.view.step;
        let sc = self.supercap;
        let i_sc = source_current(self.u_c, self.r_sc_step, s.i_esc - i_dc, s.p_esc_w)?;
        let u_sc = self.u_c - self.r_sc_step * i_sc;
        Some(ScSide {
            i_dc,
            i_sc,
            u_sc,
            p_dc_in: self.dcdc.input_power(u_sc * i_dc, i_dc),
            u_c_next: self.u_c - i_sc * s.dt_s / sc.capacitance_f,
        })
    }

    /// The DC/DC output current at which the supercapacitor carries `i_sc` (A): with its
    /// terminals at `U_sc(i_sc)`, `I_DC,o = I_c + P_eSC/U_sc − I_sc` (decreasing in `i_sc`);
    /// `+∞` where `U_sc ≤ 0`.
    #[inline]
    pub fn dc_for_supercap(&self, i_sc: f64) -> f64 {
        let s = self.view.step;
        if s.p_esc_w == 0.0 {
            return s.i_esc - i_sc;
        }
        let u = self.u_c - self.r_sc_step * i_sc;
        if u > 0.0 {
            s.i_esc + s.p_esc_w / u - i_sc
        } else {
            f64::INFINITY
        }
    }

    /// The battery and engine side for alternator current `i_alt` and a DC/DC input power;
    /// `None` when the battery cannot deliver that power.
    #[inline(always)]
    pub fn bat_side(&self, i_alt: f64, p_dc_in: f64) -> Option<BatSide> {
        self.bat_side_with(i_alt, self.view.alt_efficiency_or_one(i_alt), p_dc_in)
    }

    /// [`DualNet::bat_side`] with the alternator efficiency at `i_alt` already looked up
    /// (it does not depend on the DC/DC choice).
    #[inline(always)]
    pub fn bat_side_with(&self, i_alt: f64, eta: f64, p_dc_in: f64) -> Option<BatSide> {
        let s = self.view.step;
        let b = self.bat;
        let (i_bat, r) = b.bus_current(s.i_aux - i_alt, s.p_aux_w + p_dc_in)?;
        let u_bat = b.u_src - r * i_bat;
        let a = alternator_to_engine(&self.view, self.inv_omega_alt, i_alt, eta, u_bat);
        Some(BatSide {
            i_bat,
            r,
            u_bat,
            eta,
            p_alt_e: a.p_alt_e,
            p_alt_m: a.p_alt_m,
            t_alt: a.t_alt,
            t_ice: a.t_ice,
            p_brake: a.p_brake,
        })
    }

    /// The admissible DC/DC output currents: converter limit, supercapacitor current limit
    /// and voltage limits after the step (the hard upper limit; below, the floor above the
    /// battery, [`DualNet::u_c_floor`]).
    pub fn dc_range(&self) -> Result<(f64, f64), Infeasible> {
        let s = self.view.step;
        let sc = self.supercap;
        if self.u_c > sc.hard_max_v + 1e-9 {
            // Already beyond the hard limit: no DC/DC current (it can only charge) makes
            // this state admissible.
            return Err(Infeasible::SupercapVoltage {
                u_v: self.u_c,
                min_v: sc.hard_min_v,
                max_v: sc.hard_max_v,
            });
        }
        let c_dt = sc.capacitance_f / s.dt_s;
        let lo = 0f64
            .max(self.dc_for_supercap(((self.u_c - self.u_c_floor) * c_dt).min(sc.current_max_a)));
        let hi = self
            .dcdc
            .current_max_a
            .min(self.dc_for_supercap(((self.u_c - sc.hard_max_v) * c_dt).max(-sc.current_max_a)));
        if lo > hi + 1e-9 {
            let i_dc = hi.clamp(0.0, self.dcdc.current_max_a);
            return Err(match self.sc_side(i_dc) {
                None => self.supercap_power(i_dc),
                Some(side) if side.u_c_next < self.u_c_floor => self.below_floor(side.u_c_next),
                Some(_) => Infeasible::DcdcCurrent {
                    i_a: lo,
                    max_a: self.dcdc.current_max_a,
                },
            });
        }
        Ok((lo, hi.max(lo)))
    }

    /// The limit broken when the supercapacitor cannot deliver the eSC at DC/DC current
    /// `i_dc`.
    fn supercap_power(&self, i_dc: f64) -> Infeasible {
        Infeasible::StoragePower {
            p_w: self.view.step.p_esc_w,
            max_w: max_power(self.u_c, self.r_sc_step, self.view.step.i_esc - i_dc),
        }
    }

    /// The limit a U_c of `u_v` after the step breaks when it is below the floor.
    fn below_floor(&self, u_v: f64) -> Infeasible {
        let sc = self.supercap;
        if self.u_c_floor > sc.hard_min_v {
            Infeasible::SupercapBelowBattery {
                u_v,
                floor_v: self.u_c_floor,
                margin_v: sc.battery_margin_v,
            }
        } else {
            Infeasible::SupercapVoltage {
                u_v,
                min_v: sc.hard_min_v,
                max_v: sc.hard_max_v,
            }
        }
    }

    /// The largest alternator current up to `want` that the engine's full load allows with
    /// DC/DC current `i_dc` (bisection when full load binds).
    pub fn largest_admissible_alt(&self, want: f64, i_dc: f64) -> f64 {
        let over = |i: f64| {
            matches!(
                self.evaluate([i, i_dc]),
                Err(Infeasible::EngineTorque { .. })
            )
        };
        if !over(want) {
            return want;
        }
        let (mut ok, mut bad) = (0.0, want);
        for _ in 0..60 {
            let mid = 0.5 * (ok + bad);
            if over(mid) {
                bad = mid;
            } else {
                ok = mid;
            }
        }
        ok
    }

    /// Checks a control pair's limits other than the supercapacitor side's; the stored-charge
    /// current and the SOC after the step.
    #[inline(always)]
    fn check(&self, i_alt: f64, bs: &BatSide) -> Result<(f64, f64), Infeasible> {
        let s = self.view.step;
        let b = &self.limits;
        let tol = 1e-9;
        if !(i_alt >= -tol && i_alt <= s.i_alt_max + tol) {
            return Err(Infeasible::AlternatorCurrent {
                i_a: i_alt,
                max_a: s.i_alt_max,
            });
        }
        check_alternator_rise(s, self.i_alt_prev, i_alt)?;
        check_battery_current(b, &self.bat, self.soc, bs.i_bat)?;
        let (_, i_sat) = self.alt_range();
        let at_limit = at_alternator_limit(i_alt, i_sat, bs.t_ice, s.t_ice_max);
        check_regulator_window(&self.bat, i_alt, bs.u_bat, at_limit)?;
        let i_stored = b.stored_current(bs.i_bat);
        let soc_next = self.soc_after(i_stored)?;
        if bs.t_ice > s.t_ice_max * (1.0 + tol) + tol {
            return Err(Infeasible::EngineTorque {
                t_nm: bs.t_ice,
                max_nm: s.t_ice_max,
            });
        }
        Ok((i_stored, soc_next))
    }

    /// Fuel rate and stored-charge current ([`BusFlows::i_stored`]) for a pair inside the
    /// admissible ranges, `None` if a limit breaks: the search's path, the same physics as
    /// [`DualNet::evaluate`].
    #[inline(always)]
    pub fn fuel_and_charge(&self, i_alt: f64, eta: f64, side: &ScSide) -> Option<(f64, f64)> {
        let bs = self.bat_side_with(i_alt, eta, side.p_dc_in)?;
        let (i_stored, _) = self.check(i_alt, &bs).ok()?;
        Some((self.view.cost_rate(bs.t_ice), i_stored))
    }

    #[doc(hidden)]
    /// The lean form of this step for the search ([`DualSearchNet`]), on the cost map
    /// ([`StepView::cost`]).
    #[inline(always)]
    pub fn lean(&self) -> DualSearchNet<SearchCut<'a>> {
        self.lean_with(self.view.cost_curve().prepared())
    }

    /// The lean form on an [`EvenCut`] when the fuel map's torque axis is evenly spaced.
    #[inline(always)]
    pub fn lean_even(&self) -> Option<DualSearchNet<EvenCut<'a>>> {
        Some(self.lean_with(self.view.cost_curve().prepared().even()?))
    }

    #[inline(always)]
    fn lean_with<C: Curve>(&self, fuel: C) -> DualSearchNet<C> {
        let s = self.view.step;
        let b = &self.limits;
        let tol = 1e-9;
        DualSearchNet {
            i_aux: s.i_aux,
            p_aux: s.p_aux_w,
            bat: self.bat,
            u_alt_map: self.view.u_alt_map,
            drag_w: s.p_alt_drag_w,
            inv_omega_alt: self.inv_omega_alt,
            rho: self.view.rho,
            shaft: LeanShaft::of(s),
            i_alt_lo: -tol,
            i_alt_hi: s.i_alt_max + tol,
            i_alt_sat: self.alt_range().1,
            t_ice_max: s.t_ice_max,
            prev: self.i_alt_prev.unwrap_or(f64::NEG_INFINITY),
            rise_max: if self.i_alt_prev.is_some() {
                s.alt_step_a + 1e-9
            } else {
                f64::INFINITY
            },
            i_bat_lo: (b.current_min_a - tol).max(-self.bat.charge_limit_a - tol),
            i_bat_hi: b.current_max_a + tol,
            charge_efficiency: b.charge_efficiency,
            soc: self.soc,
            dt: s.dt_s,
            capacity_as: b.capacity_as,
            soc_lo: b.soc_min - tol,
            soc_hi: b.soc_max + tol,
            full_load: s.t_ice_max * (1.0 + tol) + tol,
            fuel_cut: s.fuel_cut,
            t_fuel_cut: s.t_fuel_cut,
            fuel,
        }
    }

    /// All flows for `[I_alt, I_DC,o]`, or the first limit it breaks.
    pub fn evaluate(&self, u: [f64; 2]) -> Result<DualFlows, Infeasible> {
        let [i_alt, i_dc] = u;
        let s = self.view.step;
        let sc = self.supercap;
        let tol = 1e-9;
        let dc_max = self.dcdc.current_max_a;
        if !(i_dc >= -tol && i_dc <= dc_max + tol) {
            return Err(Infeasible::DcdcCurrent {
                i_a: i_dc,
                max_a: dc_max,
            });
        }
        let side = self
            .sc_side(i_dc.clamp(0.0, dc_max))
            .ok_or_else(|| self.supercap_power(i_dc))?;
        if side.i_sc.abs() > sc.current_max_a + tol {
            return Err(Infeasible::DcdcCurrent {
                i_a: i_dc,
                max_a: dc_max,
            });
        }
        if side.u_c_next < self.u_c_floor - tol {
            return Err(self.below_floor(side.u_c_next));
        }
        if side.u_c_next > sc.hard_max_v + tol {
            return Err(Infeasible::SupercapVoltage {
                u_v: side.u_c_next,
                min_v: self.u_c_floor,
                max_v: sc.hard_max_v,
            });
        }
        let i_alt_c = i_alt.clamp(0.0, s.i_alt_max);
        let bs = self.bat_side(i_alt_c, side.p_dc_in).ok_or_else(|| {
            let b = self.bat;
            Infeasible::StoragePower {
                p_w: s.p_aux_w + side.p_dc_in,
                max_w: max_power(b.u_src, b.r_dis, s.i_aux - i_alt_c),
            }
        })?;
        let (i_stored, soc_next) = self.check(i_alt, &bs)?;
        let (p_gb_loss, p_clutch_loss) = drivetrain_losses(s, bs.t_ice - self.view.rho * bs.t_alt);
        let u_p = self.bat.pol.mean(bs.i_bat);
        let (fuel_rate, cost_rate) = self.view.fuel_and_cost_rates(bs.t_ice);
        let p_dc_out = side.u_sc * side.i_dc;
        Ok(DualFlows {
            bus: BusFlows {
                i_alt: i_alt_c,
                i_bat: bs.i_bat,
                i_stored,
                charge_limit_a: self.bat.charge_limit_a,
                u_oc: self.bat.u_oc,
                u_bat: bs.u_bat,
                eta_alt: bs.eta,
                p_alt_e: bs.p_alt_e,
                p_alt_m: bs.p_alt_m,
                t_alt: bs.t_alt,
                t_ice: bs.t_ice,
                fuel_rate,
                cost_rate,
                emissions: self.view.emission_rates(bs.t_ice),
                p_brake: bs.p_brake,
                p_gb_loss,
                p_clutch_loss,
                p_bat_loss: self.bat.ohmic(bs.i_bat) * bs.i_bat * bs.i_bat,
                u_p,
                p_pol: u_p * bs.i_bat,
                p_loads: bs.u_bat * s.i_aux + s.p_aux_w + side.u_sc * s.i_esc + s.p_esc_w,
            },
            i_dc_out: side.i_dc,
            i_dc_in: side.p_dc_in / bs.u_bat,
            p_dc_in: side.p_dc_in,
            p_dc_out,
            i_sc: side.i_sc,
            u_c: self.u_c,
            u_sc: side.u_sc,
            p_sc_loss: sc.resistance_ohm * side.i_sc * side.i_sc,
            soc_next,
            u_c_next: side.u_c_next,
            u_p_next: self.bat.pol.end(bs.i_bat),
        })
    }

    /// The bus voltage while the starter draws `ss.crank_current_a` on top of the auxiliary
    /// loads, V: `U_oc − U_p − R_0·I` with `U_p` the polarisation the step leaves with the
    /// engine off and `I` the auxiliary loads' `I_c + P/U` plus the starter's (the eSC is on
    /// the supercapacitor; the DC/DC is idle while stopped, [`DualNet::evaluate_off`]).
    /// `None` when the battery cannot deliver it at all.
    #[inline]
    pub fn cranking_voltage(&self, ss: &StartStop) -> Option<f64> {
        let s = self.view.step;
        let (i_off, _) = self.bat.bus_current(s.i_aux, s.p_aux_w)?;
        let u0 = self.bat.u_oc - self.bat.pol.end_total(i_off);
        let r0 = self.bat.r0_dis;
        let i = source_current(u0, r0, s.i_aux + ss.crank_current_a, s.p_aux_w)?;
        Some(u0 - r0 * i)
    }

    /// The SOC after the step at stored-charge current `i_stored` (A), or the SOC limit it
    /// breaks: what a running and a stopped engine's steps both check.
    #[inline(always)]
    fn soc_after(&self, i_stored: f64) -> Result<f64, Infeasible> {
        let (l, tol) = (&self.limits, 1e-9);
        let soc_next = self.soc - i_stored * self.view.step.dt_s / l.capacity_as;
        if soc_next < l.soc_min - tol || soc_next > l.soc_max + tol {
            return Err(Infeasible::Soc {
                soc: soc_next,
                min: l.soc_min,
                max: l.soc_max,
            });
        }
        Ok(soc_next)
    }

    /// All flows of the step with the engine stopped: no fuel and no alternator; the DC/DC
    /// idle (ASSUMED, docs/model.md "Start-stop": with no alternator, charge moved into the
    /// supercapacitor comes from the battery at both stores' and the converter's losses),
    /// so the supercapacitor alone feeds the eSC, above the floor a bus at no charge
    /// leaves (`U_oc` at the step's end plus the margin); the battery carries the
    /// auxiliary loads. With `crank`, also the starter's mean current `I_crank·t_crank/Δt`
    /// and the restart fuel `restart_idle_s·ṁ_idle/Δt`, and the cranking voltage checked
    /// against its floor ([`crate::start_stop`]).
    pub fn evaluate_off(&self, ss: &StartStop, crank: bool) -> Result<DualFlows, Infeasible> {
        let s = self.view.step;
        let sc = self.supercap;
        let tol = 1e-9;
        let side = self.sc_side(0.0).ok_or_else(|| self.supercap_power(0.0))?;
        if side.i_sc.abs() > sc.current_max_a + tol {
            return Err(Infeasible::DcdcCurrent {
                i_a: 0.0,
                max_a: self.dcdc.current_max_a,
            });
        }
        let floor = sc
            .hard_min_v
            .max(self.bat.end_voltage(0.0) + sc.battery_margin_v);
        if side.u_c_next < floor - tol {
            return Err(if floor > sc.hard_min_v {
                Infeasible::SupercapBelowBattery {
                    u_v: side.u_c_next,
                    floor_v: floor,
                    margin_v: sc.battery_margin_v,
                }
            } else {
                Infeasible::SupercapVoltage {
                    u_v: side.u_c_next,
                    min_v: sc.hard_min_v,
                    max_v: sc.hard_max_v,
                }
            });
        }
        let i_crank = ss.mean_crank_current(crank, s.dt_s);
        let b = self.bat;
        let (i_bat, r) =
            b.bus_current(s.i_aux + i_crank, s.p_aux_w)
                .ok_or(Infeasible::StoragePower {
                    p_w: s.p_aux_w,
                    max_w: max_power(b.u_src, b.r_dis, s.i_aux + i_crank),
                })?;
        let l = &self.limits;
        check_battery_current(l, &b, self.soc, i_bat)?;
        let i_stored = l.stored_current(i_bat);
        let soc_next = self.soc_after(i_stored)?;
        if crank {
            ss.check_cranking(self.cranking_voltage(ss), || Infeasible::StoragePower {
                p_w: s.p_aux_w,
                max_w: max_power(b.u_src, b.r0_dis, s.i_aux + ss.crank_current_a),
            })?;
        }
        let bus = ss.stopped_bus(&self.view, &b, i_bat, r, i_stored, crank, |u_bat| {
            u_bat * (s.i_aux + i_crank) + s.p_aux_w + side.u_sc * s.i_esc + s.p_esc_w
        });
        Ok(DualFlows {
            bus,
            i_dc_out: 0.0,
            i_dc_in: 0.0,
            p_dc_in: side.p_dc_in,
            p_dc_out: 0.0,
            i_sc: side.i_sc,
            u_c: self.u_c,
            u_sc: side.u_sc,
            p_sc_loss: sc.resistance_ohm * side.i_sc * side.i_sc,
            soc_next,
            u_c_next: side.u_c_next,
            u_p_next: b.pol.end(i_bat),
        })
    }

    /// `∂H_a/∂U_c` at fixed controls (spec (39)/(43)/(44) for this model), W/V:
    ///
    /// `∂H_a/∂U_c = Q_lhv·(dṁ/dT)·(dT_ice/dT_alt)·∂T_alt/∂U_c − (λ1/Q_bat)·∂I_stored/∂U_c
    /// − (λ2/C_sc)·∂I_sc/∂U_c + λd·Θ'(U_c)`
    ///
    /// with, from `I_sc = k + P_eSC/U_sc`, `U_sc = U_c − R'·I_sc` (`k = I_c − I_DC,o`,
    /// `R' = R_sc + Δt/(2C)`): `∂I_sc/∂U_c = −(I_sc − k)/(U_sc − R'·(I_sc − k))` (0 for a
    /// current-defined eSC; spec (43) for a power); `∂P_DC,i/∂U_c = (I_DC,o/η_DC)·∂U_sc/∂U_c`
    /// with `∂U_sc/∂U_c = 1 − R'·∂I_sc/∂U_c`; `∂I_bat/∂U_c = (∂P_DC,i/∂U_c)·U_bat /
    /// (U_bat² − R·(P_aux + P_DC,i))` (implicit derivative of `I_bat = k_b + (P_aux +
    /// P_DC,i)/U_bat`), `∂U_bat/∂U_c = −R·∂I_bat/∂U_c` and `∂T_alt/∂U_c =
    /// I_alt·(∂U_bat/∂U_c)/ω_alt` (the alternator's losses do not depend on its voltage).
    pub fn dh_du_c(&self, f: &DualFlows, c: &Costates) -> f64 {
        let s = self.view.step;
        let r = if f.i_bat > 0.0 {
            self.bat.r_dis
        } else {
            self.bat.r_chg
        };
        let x = f.i_sc - (s.i_esc - f.i_dc_out); // the power part's current P_eSC/U_sc
        let di_sc = if s.p_esc_w == 0.0 {
            0.0
        } else {
            -x / (f.u_sc - self.r_sc_step * x)
        };
        let du_sc = 1.0 - self.r_sc_step * di_sc;
        let dp = f.i_dc_out / self.dcdc.efficiency * du_sc; // ∂P_DC,i/∂U_c at fixed I_DC,o
        let p_bus = s.p_aux_w + f.p_dc_in;
        let di_bat = dp * f.u_bat / (f.u_bat * f.u_bat - r * p_bus);
        let du_bat = -r * di_bat;
        let dt_alt = if f.i_alt > 0.0 {
            f.i_alt * du_bat * self.inv_omega_alt
        } else {
            0.0
        };
        // The engine torque follows the alternator torque unless the brakes' clamp holds it;
        // `cost_slope` is zero where the fuel is cut.
        let follows = f.t_ice > s.t_ice_min || s.t_ps >= 0.0;
        let dfuel = if follows {
            self.view.cost_slope(f.t_ice) * self.view.rho * dt_alt
        } else {
            0.0
        };
        // The SOC moves with the stored charge: η_coul·∂I_bat/∂U_c while charging.
        let di_stored = if f.i_bat < 0.0 {
            self.limits.charge_efficiency * di_bat
        } else {
            di_bat
        };
        self.view.lhv * dfuel
            - c.lambda1 / self.limits.capacity_as * di_stored
            - c.lambda2 / self.supercap.capacitance_f * di_sc
            + c.lambda_d * self.supercap.penalty_slope(self.u_c)
    }
}

#[doc(hidden)]
/// A step of the dual net reduced to what the search's inner loop needs, every per-step
/// quantity computed once: [`DualNet::fuel_and_charge`]'s arithmetic in the same order, so
/// the same bits (a test holds them so), with its limit checks as comparisons against
/// bounds prepared once.
#[derive(Clone, Copy, Debug)]
pub struct DualSearchNet<C> {
    i_aux: f64,
    p_aux: f64,
    bat: BatteryAt,
    u_alt_map: f64,
    drag_w: f64,
    inv_omega_alt: f64,
    rho: f64,
    shaft: LeanShaft,
    i_alt_lo: f64,
    i_alt_hi: f64,
    /// The alternator's limit this step (its maximum or the rate ceiling), A, and the
    /// engine's full load, N·m: where the regulator saturates.
    i_alt_sat: f64,
    t_ice_max: f64,
    /// The previous step's current (−∞ without a rate limit) and the largest rise, A.
    prev: f64,
    rise_max: f64,
    i_bat_lo: f64,
    i_bat_hi: f64,
    charge_efficiency: f64,
    soc: f64,
    dt: f64,
    capacity_as: f64,
    soc_lo: f64,
    soc_hi: f64,
    full_load: f64,
    fuel_cut: bool,
    t_fuel_cut: f64,
    fuel: C,
}

impl<C: Curve> DualSearchNet<C> {
    /// [`DualNet::fuel_and_charge`]: fuel rate (kg/s) and stored-charge current (A) for
    /// alternator current `i_alt` at efficiency `eta` with the supercapacitor side `side`,
    /// `None` where a limit breaks.
    #[inline(always)]
    pub fn fuel_and_charge(&self, i_alt: f64, eta: f64, side: &ScSide) -> Option<(f64, f64)> {
        let (t, i_stored) = self.torque_and_charge(i_alt, self.u_alt_map * i_alt / eta, side);
        self.fuel(t).map(|m| (m, i_stored))
    }

    /// Engine torque (N·m; +∞ where a limit other than full load breaks) and stored-charge
    /// current (A) for alternator current `i_alt` whose map term `U_map·I/η` is `w` (W).
    /// Straight-line code: the solvability and limit tests become one mask.
    #[inline(always)]
    fn torque_and_charge(&self, i_alt: f64, w: f64, side: &ScSide) -> (f64, f64) {
        let b = &self.bat;
        let (solvable, i_bat, r) =
            b.bus_current_masked(self.i_aux - i_alt, self.p_aux + side.p_dc_in);
        let u_bat = b.u_src - r * i_bat;
        let p_alt_m = if i_alt > 0.0 {
            self.drag_w + w + (u_bat - self.u_alt_map) * i_alt
        } else {
            self.drag_w
        };
        let t_ice = self.shaft.torque(self.rho * (p_alt_m * self.inv_omega_alt));
        let i_stored = stored_current(self.charge_efficiency, i_bat);
        let soc_next = self.soc - i_stored * self.dt / self.capacity_as;
        let broken = i_alt < self.i_alt_lo
            || i_alt > self.i_alt_hi
            || i_alt - self.prev > self.rise_max
            || i_bat < self.i_bat_lo
            || i_bat > self.i_bat_hi
            || soc_next < self.soc_lo
            || soc_next > self.soc_hi
            || below_regulator_window(
                b,
                i_alt,
                u_bat,
                at_alternator_limit(i_alt, self.i_alt_sat, t_ice, self.t_ice_max),
            );
        let t = if solvable && !broken {
            t_ice
        } else {
            f64::INFINITY
        };
        (t, i_stored)
    }

    /// Cost rate (kg/s) at engine torque `t`, `None` above full load: the rate the search
    /// minimises, on [`StepView::cost`] (the fuel rate when no pollutant is priced).
    #[inline(always)]
    pub fn fuel(&self, t: f64) -> Option<f64> {
        (t <= self.full_load).then(|| fuel_rate(&self.fuel, self.fuel_cut, self.t_fuel_cut, t))
    }

    /// Every current of `alt` with the supercapacitor side `side`, in passes over the
    /// whole axis so that the processor overlaps the candidates' long chains (a square
    /// root and a division each): fills `out.fuel[..n]` (kg/s, +∞ where a limit breaks)
    /// and `out.stored[..n]` (A). The bits of [`DualSearchNet::fuel_and_charge`] point by
    /// point.
    #[inline(always)]
    pub fn scan(&self, alt: &AltAxis, side: &ScSide, out: &mut AltScan) {
        let n = alt.n;
        for j in 0..n {
            (out.torque[j], out.stored[j]) = self.torque_and_charge(alt.i[j], alt.w[j], side);
        }
        let (cut, t_cut) = (self.fuel_cut, self.t_fuel_cut);
        fuel_rates(
            &self.fuel,
            cut,
            t_cut,
            self.full_load,
            &out.torque[..n],
            &mut out.fuel,
        );
    }
}

#[doc(hidden)]
/// What [`DualSearchNet::scan`] gives for each alternator candidate: fuel rate (kg/s, +∞
/// where a limit breaks) and stored-charge current (A). Made once per search, reused for
/// every DC/DC current.
#[derive(Clone, Debug)]
pub struct AltScan {
    /// Fuel rates, kg/s.
    pub fuel: [f64; MAX_AXIS_POINTS],
    /// Stored-charge currents, A.
    pub stored: [f64; MAX_AXIS_POINTS],
    /// Engine torques on the way to the fuel rates, N·m.
    torque: [f64; MAX_AXIS_POINTS],
}

impl Default for AltScan {
    fn default() -> Self {
        AltScan {
            fuel: [0.0; MAX_AXIS_POINTS],
            stored: [0.0; MAX_AXIS_POINTS],
            torque: [0.0; MAX_AXIS_POINTS],
        }
    }
}

#[doc(hidden)]
/// A step's alternator candidates, with what depends on the current alone computed once:
/// the current `I` (A) and the map term `U_map·I/η(I)` (W; η = 1 at 0 A).
#[derive(Clone, Debug)]
pub struct AltAxis {
    /// Number of candidates (≤ [`MAX_AXIS_POINTS`]).
    pub n: usize,
    /// Currents, A.
    pub i: [f64; MAX_AXIS_POINTS],
    w: [f64; MAX_AXIS_POINTS],
}

impl AltAxis {
    /// The candidates of `alt` (its first [`MAX_AXIS_POINTS`] points) at step `view`.
    #[inline]
    pub fn new(view: &StepView, alt: &Linspace) -> Self {
        let n = alt.len().min(MAX_AXIS_POINTS);
        let mut ax = AltAxis {
            n,
            i: [0.0; MAX_AXIS_POINTS],
            w: [0.0; MAX_AXIS_POINTS],
        };
        for j in 0..n {
            let i = alt.get(j);
            let eta = view.alt_efficiency_or_one(i);
            (ax.i[j], ax.w[j]) = (i, view.u_alt_map * i / eta);
        }
        ax
    }
}

/// The augmented Hamiltonian (34) of a step's flows, W:
/// `H_a = P_fuel − λ1·I_stored/Q_bat − λ2·I_sc/C_sc + λd·Θ(U_c)`.
#[inline]
pub fn hamiltonian_dual(
    f: &DualFlows,
    c: &crate::hamiltonian::Costates,
    lhv: f64,
    capacity_as: f64,
    capacitance_f: f64,
    theta: f64,
) -> f64 {
    crate::hamiltonian::h_dual(
        f.cost_rate,
        f.i_stored,
        f.i_sc,
        c.lambda1 / capacity_as,
        c.lambda2 / capacitance_f,
        c.lambda_d * theta,
        lhv,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::step::Clutch;
    use crate::table::{AxisRef, Cut, Uniform};
    use proptest::prelude::*;

    const T_NODES: [f64; 5] = [0.0, 40.0, 80.0, 120.0, 160.0];
    const T_UNEVEN: [f64; 5] = [0.0, 30.0, 80.0, 120.0, 160.0];
    const FUEL: [f64; 5] = [2.0e-4, 6.0e-4, 1.1e-3, 1.7e-3, 2.4e-3];
    const I_NODES: [f64; 4] = [1.0, 41.0, 81.0, 121.0];
    const ETA: [f64; 4] = [0.45, 0.68, 0.64, 0.55];

    proptest! {
        // Many cases: a limit binds only in a narrow band of the inputs.
        #![proptest_config(ProptestConfig::with_cases(4000))]
        /// The search's lean form gives the very bits of `fuel_and_charge` (the path
        /// `evaluate` shares): the same fuel rate and stored-charge current, `None` exactly
        /// where a limit breaks. Over every clutch state, fuel cut-off on and off, power
        /// loads, a rate limit, charge acceptance and SOC limits that bind, and on even
        /// and uneven torque axes.
        #[test]
        fn lean_is_fuel_and_charge(
            clutch in 0u8..3,
            t_ps in -60.0f64..150.0,
            omega in 80.0f64..600.0,
            i_aux in 0.0f64..120.0,
            p_aux in prop_oneof![Just(0.0), 0.0f64..3000.0],
            p_esc in prop_oneof![Just(0.0), 0.0f64..6000.0],
            fuel_cut: bool,
            even: bool,
            prev in prop_oneof![Just(None), (0.0f64..120.0).prop_map(Some)],
            charge_limit in 5.0f64..60.0,
            soc in prop_oneof![0.3f64..0.7, 0.6999f64..0.7],
            u_c in 13.0f64..16.5,
            i_alt in -1.0f64..125.0,
            i_dc in 0.0f64..60.0,
            u_min in prop_oneof![Just(f64::NEG_INFINITY), 11.0f64..14.5],
        ) {
            let s = DriveStep {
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
                t_fuel_cut: -12.0,
                i_alt_max: 120.0,
                alt_step_a: if prev.is_some() { 20.0 } else { f64::INFINITY },
                p_alt_drag_w: 150.0,
                i_aux,
                p_aux_w: p_aux,
                p_esc_w: p_esc,
                ..DriveStep::default()
            };
            let view = StepView {
                step: &s,
                fuel: Cut {
                    axis: if even {
                        AxisRef { nodes: &T_NODES, uniform: Some(Uniform::new(0.0, 40.0, 5)) }
                    } else {
                        AxisRef { nodes: &T_UNEVEN, uniform: None }
                    },
                    values: &FUEL,
                },
                cost: None,
                emissions: None,
                eta: Cut {
                    axis: AxisRef { nodes: &I_NODES, uniform: Some(Uniform::new(1.0, 40.0, 4)) },
                    values: &ETA,
                },
                lhv: 42.6e6,
                rho: 2.5,
                u_alt_map: 14.3,
            };
            let bat = BatteryAt::unpolarised(12.7, 0.012, 0.015, charge_limit)
                .regulated(u_min, f64::INFINITY);
            let limits = BatteryLimits {
                capacity_as: 70.0 * 3600.0,
                soc_min: 0.3,
                soc_max: 0.7,
                current_min_a: -150.0,
                current_max_a: 400.0,
                charge_efficiency: 0.9,
            };
            let (sc, dcdc) = (Supercap::default(), Dcdc::default());
            let p = DualNet::new(0, view, soc, u_c, bat, limits, &sc, &dcdc);
            let p = match prev {
                Some(i) => p.after(i),
                None => p,
            };
            let Some(side) = p.sc_side(i_dc) else { return Ok(()) };
            let eta = view.alt_efficiency_or_one(i_alt);
            let want = p.fuel_and_charge(i_alt, eta, &side);
            let got = p.lean().fuel_and_charge(i_alt, eta, &side);
            prop_assert_eq!(got, want);
            match p.lean_even() {
                Some(e) => prop_assert_eq!(e.fuel_and_charge(i_alt, eta, &side), want),
                None => prop_assert!(!even),
            }
            // The axis scan: point by point the same.
            let axis = AltAxis::new(&view, &Linspace::new(0.0, i_alt.max(1.0), 7));
            let mut out = AltScan::default();
            p.lean().scan(&axis, &side, &mut out);
            for j in 0..axis.n {
                let one = p.fuel_and_charge(axis.i[j], view.alt_efficiency_or_one(axis.i[j]), &side);
                let got = (out.fuel[j] < f64::INFINITY).then_some((out.fuel[j], out.stored[j]));
                prop_assert_eq!(got, one, "candidate {}", j);
            }
        }
    }
}
