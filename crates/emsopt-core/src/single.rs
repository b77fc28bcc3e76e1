//! Case study 1, the single-storage structure (spec (13)): every load on the battery bus,
//! `I_bat = I_aux + I_eSC − I_alt`.
//!
//! [`Single::point`] prepares one step at the measured SOC (what all candidate controls
//! share); [`Point1::evaluate`] gives every power flow for one alternator current, or the
//! limit it breaks. Strategies, the minimiser and the simulation all go through it, so
//! they all see the same plant.

use crate::battery::{Battery, BatteryAt};
use crate::drive::{Clutch, Drive, StepView};
use std::fmt;

/// A limit an operating point breaks. `Copy`, so the hot path never allocates for it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Infeasible {
    /// Alternator current outside `[0, I_alt,max]`, A.
    AlternatorCurrent { i_a: f64, max_a: f64 },
    /// Engine torque above full load, N·m.
    EngineTorque { t_nm: f64, max_nm: f64 },
    /// Battery current outside its limits, A.
    BatteryCurrent { i_a: f64, min_a: f64, max_a: f64 },
    /// SOC after the step outside its limits, fraction.
    Soc { soc: f64, min: f64, max: f64 },
    /// Supercapacitor voltage outside its limits, V.
    SupercapVoltage { u_v: f64, min_v: f64, max_v: f64 },
    /// A power beyond what a storage can deliver, `P > U²/(4R)`, W.
    StoragePower { p_w: f64, max_w: f64 },
    /// DC/DC output current outside its limits, A.
    DcdcCurrent { i_a: f64, max_a: f64 },
}

impl fmt::Display for Infeasible {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Infeasible::AlternatorCurrent { i_a, max_a } => {
                write!(f, "alternator current {i_a:.2} A outside [0, {max_a:.2}] A")
            }
            Infeasible::EngineTorque { t_nm, max_nm } => {
                write!(
                    f,
                    "engine torque {t_nm:.2} N·m above full load {max_nm:.2} N·m"
                )
            }
            Infeasible::BatteryCurrent { i_a, min_a, max_a } => {
                write!(f, "battery current {i_a:.2} A outside [{min_a}, {max_a}] A")
            }
            Infeasible::Soc { soc, min, max } => write!(
                f,
                "battery SOC would reach {:.3} %, outside [{:.1}, {:.1}] %",
                soc * 100.0,
                min * 100.0,
                max * 100.0
            ),
            Infeasible::SupercapVoltage { u_v, min_v, max_v } => {
                write!(
                    f,
                    "supercapacitor voltage {u_v:.3} V outside [{min_v}, {max_v}] V"
                )
            }
            Infeasible::StoragePower { p_w, max_w } => {
                write!(
                    f,
                    "storage power {p_w:.0} W beyond its limit U²/(4R) = {max_w:.0} W"
                )
            }
            Infeasible::DcdcCurrent { i_a, max_a } => {
                write!(f, "DC/DC output current {i_a:.2} A outside [0, {max_a}] A")
            }
        }
    }
}

/// Every flow of one step under one control: the shared [`BusFlows`] (reached through
/// `Deref`, so `flows.t_ice` reads as before) and the SOC after the step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Flows1 {
    /// Drivetrain, alternator and battery-bus flows.
    pub bus: BusFlows,
    /// SOC at the end of the step.
    pub soc_next: f64,
}

impl std::ops::Deref for Flows1 {
    type Target = BusFlows;
    fn deref(&self) -> &BusFlows {
        &self.bus
    }
}

/// The flows both electric structures share: drivetrain, alternator and battery bus.
/// Built by [`Flows1::bus`] and [`crate::dual::Flows2::bus`] for the books and the outputs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BusFlows {
    /// Alternator current, A.
    pub i_alt: f64,
    /// Battery current (discharge > 0), A.
    pub i_bat: f64,
    /// Battery open-circuit voltage, V.
    pub u_oc: f64,
    /// Bus voltage, V.
    pub u_bat: f64,
    /// Alternator efficiency.
    pub eta_alt: f64,
    /// Alternator electrical power, W.
    pub p_alt_e: f64,
    /// Alternator mechanical power, W.
    pub p_alt_m: f64,
    /// Alternator torque, N·m.
    pub t_alt: f64,
    /// Engine torque, N·m.
    pub t_ice: f64,
    /// Fuel rate, kg/s.
    pub fuel_rate: f64,
    /// Brake power, W.
    pub p_brake: f64,
    /// Gearbox loss, W.
    pub p_gb_loss: f64,
    /// Clutch loss, W.
    pub p_clutch_loss: f64,
    /// Battery ohmic loss, W.
    pub p_bat_loss: f64,
    /// Load power, W.
    pub p_loads: f64,
}

impl Flows1 {
    /// The shared part.
    pub fn bus(&self) -> BusFlows {
        self.bus
    }
}

/// The single-storage plant over a drive, optionally with a [`SearchCache1`].
#[derive(Clone, Copy, Debug)]
pub struct Single<'a> {
    /// The drive.
    pub drive: &'a Drive,
    /// The battery.
    pub battery: &'a Battery,
    cache: Option<&'a SearchCache1>,
}

/// What the step-wise search can know before the run: for every step and every candidate
/// `I_j` of an `n`-point grid over `[0, I_alt,max]`, the factor
/// `a_j = ρ·I_j / (η(ω_alt, I_j)·ω_alt)` that turns the bus voltage into engine torque,
/// `T_ice = T_ps + ρ·P_drag/ω_alt + a_j·U_bat`. It depends on the drive only, not on the
/// battery or the SOC, so one cache serves every pass of a shooting and every battery
/// size of a sweep on the same drive.
#[derive(Clone, Debug, PartialEq)]
pub struct SearchCache1 {
    points: usize,
    a: Vec<f64>,
}

impl SearchCache1 {
    /// Builds the cache of `points` candidates per step.
    pub fn new(drive: &Drive, points: usize) -> Self {
        let n = points.max(2);
        let mut c = SearchCache1 {
            points: n,
            a: vec![0.0; n * drive.len()],
        };
        c.refresh(drive);
        c
    }

    /// Candidates per step.
    pub fn points(&self) -> usize {
        self.points
    }

    /// Recomputes the cache for `drive` in place (same number of steps and candidates as
    /// when built): a measured one-step drive refreshes it every step without allocating.
    pub fn refresh(&mut self, drive: &Drive) {
        let n = self.points;
        for (k, out) in self.a.chunks_mut(n).enumerate().take(drive.len()) {
            let v = drive.view(k);
            let s = v.step;
            let set = crate::minimiser::Linspace::new(0.0, s.i_alt_max, n);
            for (j, a) in out.iter_mut().enumerate() {
                let i = if set.n == 1 {
                    0.0
                } else {
                    crate::minimiser::ControlSet::get(&set, j)
                };
                *a = if i > 0.0 {
                    v.rho * i / (v.alt_efficiency(i) * s.omega_alt)
                } else {
                    0.0
                };
            }
        }
    }
}

/// One step prepared at a measured SOC.
#[derive(Clone, Copy, Debug)]
pub struct Point1<'a> {
    /// Step index.
    pub k: usize,
    /// The step and its map cuts.
    pub view: StepView<'a>,
    /// SOC at the start of the step, fraction.
    pub soc: f64,
    /// Battery figures at `soc`.
    pub bat: BatteryAt,
    /// `I_aux + I_eSC`, A.
    pub i_loads: f64,
    battery: &'a Battery,
    inv_omega_alt: f64,
    dt_over_q: f64,
    cache: Option<(usize, &'a [f64])>,
}

/// The chain from alternator current to engine torque at one step.
#[derive(Clone, Copy, Debug)]
struct Chain {
    i_bat: f64,
    r: f64,
    u_bat: f64,
    eta: f64,
    p_alt_e: f64,
    p_alt_m: f64,
    t_alt: f64,
    t_ice: f64,
    p_brake: f64,
}

impl<'a> Single<'a> {
    /// The plant without a search cache.
    pub fn new(drive: &'a Drive, battery: &'a Battery) -> Self {
        Single {
            drive,
            battery,
            cache: None,
        }
    }

    /// The same plant using `cache` (built for this drive) in the step-wise search.
    pub fn with_cache(self, cache: &'a SearchCache1) -> Self {
        Single {
            cache: (cache.a.len() == cache.points * self.drive.len()).then_some(cache),
            ..self
        }
    }

    /// Whether the plant carries a search cache of `points` candidates.
    pub fn has_cache(&self, points: usize) -> bool {
        self.cache.is_some_and(|c| c.points == points.max(2))
    }

    /// Number of steps.
    pub fn len(&self) -> usize {
        self.drive.len()
    }

    /// True when there is no step.
    pub fn is_empty(&self) -> bool {
        self.drive.is_empty()
    }

    /// Step `k` at SOC `soc`.
    #[inline]
    pub fn point(&self, k: usize, soc: f64) -> Point1<'a> {
        let view = self.drive.view(k);
        Point1 {
            k,
            view,
            soc,
            bat: self.battery.at(soc),
            i_loads: view.step.i_aux + view.step.i_esc,
            battery: self.battery,
            inv_omega_alt: 1.0 / view.step.omega_alt,
            dt_over_q: view.step.dt_s / self.battery.capacity_as,
            cache: self
                .cache
                .map(|c| (c.points, &c.a[k * c.points..(k + 1) * c.points])),
        }
    }
}

impl Point1<'_> {
    /// Battery capacity Q_bat, A·s.
    #[inline]
    pub fn capacity_as(&self) -> f64 {
        self.battery.capacity_as
    }

    /// The electrical-to-mechanical chain for alternator current `i_alt` (assumed within
    /// `[0, I_alt,max]`): battery current and voltage, alternator powers and torque, engine
    /// torque and brake power. The one place this physics is written; both
    /// [`Point1::evaluate`] and [`Point1::fuel_and_battery`] use it.
    #[inline(always)]
    fn chain(&self, i_alt: f64) -> Chain {
        let i_bat = self.i_loads - i_alt;
        let r = self.bat.resistance(i_bat);
        let u_bat = self.bat.u_oc - r * i_bat;
        let eta = self.view.alt_efficiency_or_one(i_alt);
        let a = alternator_to_engine(&self.view, self.inv_omega_alt, i_alt, eta, u_bat);
        Chain {
            i_bat,
            r,
            u_bat,
            eta,
            p_alt_e: a.p_alt_e,
            p_alt_m: a.p_alt_m,
            t_alt: a.t_alt,
            t_ice: a.t_ice,
            p_brake: a.p_brake,
        }
    }

    /// The cached torque factors of this step when the cache has `points` candidates and
    /// the admissible interval is the whole `[0, I_alt,max]`.
    #[inline]
    pub fn cached_factors(&self, points: usize, lo: f64, hi: f64) -> Option<&[f64]> {
        match self.cache {
            Some((n, a)) if n == points && lo == 0.0 && hi == self.view.step.i_alt_max => Some(a),
            _ => None,
        }
    }

    /// Fuel rate and battery current for candidate `i_alt` with its cached factor `a`
    /// (see [`SearchCache1`]): the same chain as [`Point1::fuel_and_battery`], with the
    /// alternator's efficiency looked up before the run.
    #[inline(always)]
    pub fn fuel_and_battery_cached(&self, i_alt: f64, a: f64) -> Option<(f64, f64)> {
        let s = self.view.step;
        let i_bat = self.i_loads - i_alt;
        let u_bat = self.bat.u_oc - self.bat.resistance(i_bat) * i_bat;
        let drag = self.view.rho * s.p_alt_drag_w * self.inv_omega_alt;
        let (t_ice, _) = shaft(s, drag + a * u_bat);
        if self.over_full_load(t_ice) {
            None
        } else {
            Some((self.view.fuel_rate(t_ice), i_bat))
        }
    }

    #[inline(always)]
    fn over_full_load(&self, t_ice: f64) -> bool {
        let tol = 1e-9;
        let max = self.view.step.t_ice_max;
        t_ice > max * (1.0 + tol) + tol
    }

    /// Fuel rate (kg/s) and battery current (A) for a current inside the interval of
    /// [`Point1::admissible`]; `None` above full load. The minimiser's fast path: the
    /// same physics as [`Point1::evaluate`] without the bookkeeping.
    #[inline(always)]
    pub fn fuel_and_battery(&self, i_alt: f64) -> Option<(f64, f64)> {
        let c = self.chain(i_alt);
        if self.over_full_load(c.t_ice) {
            None
        } else {
            Some((self.view.fuel_rate(c.t_ice), c.i_bat))
        }
    }

    /// All flows for alternator current `i_alt`, or the first limit it breaks.
    #[inline]
    pub fn evaluate(&self, i_alt: f64) -> Result<Flows1, Infeasible> {
        let s = self.view.step;
        let b = self.battery;
        let tol = 1e-9;
        if !(i_alt >= -tol && i_alt <= s.i_alt_max + tol) {
            return Err(Infeasible::AlternatorCurrent {
                i_a: i_alt,
                max_a: s.i_alt_max,
            });
        }
        let i_alt = i_alt.clamp(0.0, s.i_alt_max);
        let i_bat = self.i_loads - i_alt;
        if i_bat < b.current_min_a - tol || i_bat > b.current_max_a + tol {
            return Err(Infeasible::BatteryCurrent {
                i_a: i_bat,
                min_a: b.current_min_a,
                max_a: b.current_max_a,
            });
        }
        let soc_next = self.soc - i_bat * self.dt_over_q;
        if soc_next < b.soc_min - tol || soc_next > b.soc_max + tol {
            return Err(Infeasible::Soc {
                soc: soc_next,
                min: b.soc_min,
                max: b.soc_max,
            });
        }
        let c = self.chain(i_alt);
        if self.over_full_load(c.t_ice) {
            return Err(Infeasible::EngineTorque {
                t_nm: c.t_ice,
                max_nm: s.t_ice_max,
            });
        }
        let (p_gb_loss, p_clutch_loss) = drivetrain_losses(s, c.t_ice - self.view.rho * c.t_alt);
        Ok(Flows1 {
            bus: BusFlows {
                i_alt,
                i_bat,
                u_oc: self.bat.u_oc,
                u_bat: c.u_bat,
                eta_alt: c.eta,
                p_alt_e: c.p_alt_e,
                p_alt_m: c.p_alt_m,
                t_alt: c.t_alt,
                t_ice: c.t_ice,
                fuel_rate: self.view.fuel_rate(c.t_ice),
                p_brake: c.p_brake,
                p_gb_loss,
                p_clutch_loss,
                p_bat_loss: c.r * i_bat * i_bat,
                p_loads: c.u_bat * self.i_loads,
            },
            soc_next,
        })
    }

    /// The admissible interval `[lo, hi]` of alternator currents: alternator limit, battery
    /// current and SOC limits, and (by bisection, only when it binds) full-load torque.
    pub fn admissible(&self) -> Result<(f64, f64), Infeasible> {
        let s = self.view.step;
        let b = self.battery;
        let q_dt = b.capacity_as / s.dt_s;
        let lo = 0f64
            .max(self.i_loads - b.current_max_a)
            .max(self.i_loads - (self.soc - b.soc_min) * q_dt);
        let mut hi = s
            .i_alt_max
            .min(self.i_loads - b.current_min_a)
            .min(self.i_loads + (b.soc_max - self.soc) * q_dt);
        if lo > hi {
            // Report the binding limit at the control closest to feasibility.
            return Err(self.evaluate(hi.max(0.0)).err().unwrap_or(
                Infeasible::AlternatorCurrent {
                    i_a: lo,
                    max_a: s.i_alt_max,
                },
            ));
        }
        if let Err(e) = self.evaluate(hi) {
            let Infeasible::EngineTorque { .. } = e else {
                return Err(e);
            };
            self.evaluate(lo)?;
            let mut ok = lo;
            for _ in 0..60 {
                let mid = 0.5 * (ok + hi);
                if self.evaluate(mid).is_ok() {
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

/// The alternator side of a step, from its current to the engine torque.
#[derive(Clone, Copy, Debug)]
pub(crate) struct AltToEngine {
    pub p_alt_e: f64,
    pub p_alt_m: f64,
    pub t_alt: f64,
    pub t_ice: f64,
    pub p_brake: f64,
}

/// `P_e = U_bus·I`, `P_m = P_drag + P_e/η` (drag only at `I = 0`), `T_alt = P_m/ω_alt`, then
/// the engine torque and brake power from [`shaft`]: the one place both electric structures
/// turn an alternator current into engine torque.
#[inline(always)]
pub(crate) fn alternator_to_engine(
    view: &StepView,
    inv_omega_alt: f64,
    i_alt: f64,
    eta: f64,
    u_bus: f64,
) -> AltToEngine {
    let s = view.step;
    let p_alt_e = u_bus * i_alt;
    let p_alt_m = if i_alt > 0.0 {
        s.p_alt_drag_w + p_alt_e / eta
    } else {
        s.p_alt_drag_w
    };
    let t_alt = p_alt_m * inv_omega_alt;
    let (t_ice, p_brake) = shaft(s, view.rho * t_alt);
    AltToEngine {
        p_alt_e,
        p_alt_m,
        t_alt,
        t_ice,
        p_brake,
    }
}

/// Engine torque and brake power for an alternator load `rho_t_alt = ρ·T_alt` at the
/// engine shaft: `T_ice = max(T_ps + ρ·T_alt, T_ice,min)` when the gearbox carries braking
/// torque (the brakes take what engine drag and alternator do not), `T_ps + ρ·T_alt`
/// otherwise.
#[inline]
pub(crate) fn shaft(s: &crate::drive::DriveStep, rho_t_alt: f64) -> (f64, f64) {
    let demand = s.t_ps + rho_t_alt;
    match s.clutch {
        Clutch::Closed if s.t_ps < 0.0 && demand < s.t_ice_min => {
            // Brakes absorb (T_ice,min − demand) at the shaft, seen at the wheels.
            let p_brake = (s.t_ice_min - demand) * s.omega_ice / s.eta_gb;
            (s.t_ice_min, p_brake)
        }
        Clutch::Open => (rho_t_alt, (-s.wheel_power_w).max(0.0)),
        _ => (demand, 0.0),
    }
}

/// Gearbox and clutch losses, W, for the torque `t_shaft` the engine side puts on the
/// primary shaft.
#[inline]
pub(crate) fn drivetrain_losses(s: &crate::drive::DriveStep, t_shaft: f64) -> (f64, f64) {
    match s.clutch {
        Clutch::Open => (0.0, 0.0),
        _ if t_shaft >= 0.0 => (
            t_shaft * s.omega_in * (1.0 - s.eta_gb),
            t_shaft * (s.omega_ice - s.omega_in),
        ),
        _ => (-t_shaft * s.omega_ice * (1.0 / s.eta_gb - 1.0), 0.0),
    }
}
