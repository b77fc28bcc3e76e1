//! One step of a drive: what the cycle (or the car's sensors) fixes, the engine and
//! alternator maps cut at the step's speeds, and the mechanical chain from an alternator
//! current to the engine torque (spec section 1). Shared by both electric structures.

use crate::table::{Curve, Cut};

/// State of the clutch over a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Clutch {
    /// Engine coupled to the wheels.
    #[default]
    Closed,
    /// Launch: the engine runs at idle speed and the clutch transmits the torque.
    Slipping,
    /// Neutral, standstill or crawling to a stop: the engine idles unloaded.
    Open,
}

impl Clutch {
    /// Name used in time series.
    pub fn as_str(self) -> &'static str {
        match self {
            Clutch::Closed => "closed",
            Clutch::Slipping => "slipping",
            Clutch::Open => "open",
        }
    }
}

/// What the cycle fixes over one step. SI units.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct DriveStep {
    /// Start time, s.
    pub time_s: f64,
    /// Length Δt, s.
    pub dt_s: f64,
    /// Mean vehicle speed, m/s.
    pub speed_mps: f64,
    /// Acceleration, m/s².
    pub accel_mps2: f64,
    /// Power at the wheels `F_w·v̄`, W (negative: to be braked).
    pub wheel_power_w: f64,
    /// Engaged gear, 0 = neutral.
    pub gear: u8,
    /// Clutch state.
    pub clutch: Clutch,
    /// Engine speed ω_ice, rad/s.
    pub omega_ice: f64,
    /// Gearbox input speed R(k)·ω_w, rad/s (differs from ω_ice when the clutch slips).
    pub omega_in: f64,
    /// Alternator speed ρ·ω_ice, rad/s.
    pub omega_alt: f64,
    /// Torque the primary shaft needs, N·m: `T_w/(R·η)` in traction, `T_w·η/R` when
    /// braking through the gearbox, 0 with the clutch open.
    pub t_ps: f64,
    /// Gearbox efficiency η_gb.
    pub eta_gb: f64,
    /// Closed-throttle torque T_ice,min(ω), N·m (≤ 0).
    pub t_ice_min: f64,
    /// Full-load torque T_ice,max(ω), N·m.
    pub t_ice_max: f64,
    /// Whether the fuel may be cut (gear in, clutch closed, speed at or above the cut-off
    /// speed).
    pub fuel_cut: bool,
    /// The engine torque at or below which the fuel is cut when it may be, N·m (≤ 0):
    /// `T_ice,min` under [`FuelCutRule::ClosedThrottle`], 0 under
    /// [`FuelCutRule::NonPositiveTorque`].
    pub t_fuel_cut: f64,
    /// Alternator current limit I_alt,max(ω_alt), A.
    pub i_alt_max: f64,
    /// Alternator no-load drag P_drag(ω_alt), W, drawn at any current.
    pub p_alt_drag_w: f64,
    /// Largest rise of the alternator current over the step, A (`rate·Δt`; +∞: no rate
    /// limit; set by [`crate::powertrain::PowertrainRef::complete`], so a step built by hand
    /// from `Default` has 0 here and allows no rise once a previous current is given).
    pub alt_step_a: f64,
    /// Auxiliary load, current part, A: the load draws `i_aux + p_aux_w/U_bus`.
    pub i_aux: f64,
    /// Auxiliary load, power part, W.
    pub p_aux_w: f64,
    /// eSC load, current part, A (at the battery bus in case 1, the supercapacitor's
    /// terminals in case 2).
    pub i_esc: f64,
    /// eSC load, power part, W.
    pub p_esc_w: f64,
}

impl DriveStep {
    /// The current part of all loads, A.
    #[inline(always)]
    pub fn i_loads(&self) -> f64 {
        self.i_aux + self.i_esc
    }

    /// The power part of all loads, W.
    #[inline(always)]
    pub fn p_loads_w(&self) -> f64 {
        self.p_aux_w + self.p_esc_w
    }
}

/// What a controller in the car measures at one step (SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measured {
    /// Step length, s.
    pub dt_s: f64,
    /// Vehicle speed, m/s.
    pub speed_mps: f64,
    /// Engaged gear, 0 = neutral.
    pub gear: u8,
    /// Clutch state.
    pub clutch: Clutch,
    /// Engine speed, rad/s.
    pub omega_ice: f64,
    /// Primary-shaft torque demand, N·m.
    pub t_ps: f64,
    /// Auxiliary load, current part, A (a constant-current load).
    pub i_aux: f64,
    /// Auxiliary load, power part, W (a constant-power load).
    pub p_aux_w: f64,
    /// eSC load, current part, A.
    pub i_esc: f64,
    /// eSC load, power part, W.
    pub p_esc_w: f64,
}

/// One step of a drive with its map cuts: what a controller and the plant see.
#[derive(Clone, Copy, Debug)]
pub struct StepView<'a> {
    /// The step.
    pub step: &'a DriveStep,
    /// The fuel map `ṁ(T)` cut at the step's engine speed, kg/s.
    pub fuel: Cut<'a>,
    /// What the energy management minimises, the cost map `ṁ + Σ w_i·ṁ_i(T)` (fuel plus
    /// the priced pollutants, paper Remark 1) cut at the same speed on the same axis, kg/s;
    /// `None` when no pollutant is priced: the cost is then the fuel cut itself, looked up
    /// once ([`StepView::cost_curve`]).
    pub cost: Option<Cut<'a>>,
    /// The HC, CO and NOx maps cut at the same speed, kg/s, when the engine has them.
    pub emissions: Option<[Cut<'a>; 3]>,
    /// The alternator map `η(I)` cut at the step's alternator speed.
    pub eta: Cut<'a>,
    /// Q_lhv, J/kg.
    pub lhv: f64,
    /// Pulley ratio ρ.
    pub rho: f64,
    /// The output voltage at which the alternator map's efficiencies hold, V.
    pub u_alt_map: f64,
}

impl<'a> StepView<'a> {
    /// The curve the energy management minimises: the cost cut, or the fuel cut when no
    /// pollutant is priced.
    #[inline(always)]
    pub fn cost_curve(&self) -> Cut<'a> {
        self.cost.unwrap_or(self.fuel)
    }

    /// Fuel and cost rates at engine torque `t`, kg/s: one look-up when no pollutant is
    /// priced.
    #[inline(always)]
    pub fn fuel_and_cost_rates(&self, t: f64) -> (f64, f64) {
        let fuel = self.fuel_rate(t);
        (fuel, self.cost.map_or(fuel, |_| self.cost_rate(t)))
    }

    /// Fuel rate at engine torque `t`, kg/s, honouring the fuel cut-off ([`fuel_rate`]).
    #[inline(always)]
    pub fn fuel_rate(&self, t: f64) -> f64 {
        fuel_rate(&self.fuel, self.step.fuel_cut, self.step.t_fuel_cut, t)
    }

    /// Cost rate at engine torque `t`, kg/s: [`StepView::fuel_rate`]'s rule on the cost map.
    #[inline(always)]
    pub fn cost_rate(&self, t: f64) -> f64 {
        fuel_rate(
            &self.cost_curve(),
            self.step.fuel_cut,
            self.step.t_fuel_cut,
            t,
        )
    }

    /// HC, CO and NOx rates at engine torque `t`, kg/s, by the fuel's rule (none while the
    /// fuel is cut, the Willans line's share between the cut-off torque and zero); zeros
    /// when the engine has no pollutant maps.
    #[inline]
    pub fn emission_rates(&self, t: f64) -> [f64; 3] {
        let s = self.step;
        self.emissions.map_or([0.0; 3], |maps| {
            maps.map(|m| fuel_rate(&m, s.fuel_cut, s.t_fuel_cut, t))
        })
    }

    /// d(cost rate)/d(engine torque) at torque `t`, kg/(s·N·m), of [`StepView::cost_rate`]:
    /// zero where the fuel is cut or where a fuelled engine holds its zero-torque rate, the
    /// Willans line's `ṁ(0)/(0 − T_cut)` between the cut-off torque and zero. The fuel's own
    /// slope when no pollutant is priced.
    #[inline]
    pub fn cost_slope(&self, t: f64) -> f64 {
        let (s, cost) = (self.step, self.cost_curve());
        if t > 0.0 {
            cost.slope(t)
        } else if s.fuel_cut && t > s.t_fuel_cut {
            cost.at(0.0) / -s.t_fuel_cut
        } else {
            0.0
        }
    }

    /// Alternator efficiency at current `i` > 0 A.
    #[inline(always)]
    pub fn alt_efficiency(&self, i: f64) -> f64 {
        self.eta.at(i)
    }

    /// Alternator efficiency at `i`, or 1 at `i ≤ 0` (nothing generated, no loss but drag).
    #[inline(always)]
    pub fn alt_efficiency_or_one(&self, i: f64) -> f64 {
        if i > 0.0 {
            self.alt_efficiency(i)
        } else {
            1.0
        }
    }
}

/// Which engine torques let the fuel be cut (spec section 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum FuelCutRule {
    /// With the fuel cut, a closed-throttle engine delivers exactly its drag torque
    /// `T_ice,min(ω)`: the fuel is cut only when the required torque is at or below it (the
    /// brakes take the rest); between `T_ice,min` and zero the engine runs at part throttle
    /// on the Willans line, zero fuel at `T_ice,min` joining the map's `ṁ(0, ω)`.
    #[default]
    ClosedThrottle,
    /// The first revision's rule, kept for comparison: the fuel is cut whenever the required
    /// torque is ≤ 0, so alternator energy made in any deceleration is free.
    NonPositiveTorque,
}

impl FuelCutRule {
    /// The torque at or below which the fuel is cut at a step whose closed-throttle torque
    /// is `t_ice_min` (≤ 0), N·m.
    #[inline]
    pub fn threshold(self, t_ice_min: f64) -> f64 {
        match self {
            FuelCutRule::ClosedThrottle => t_ice_min,
            FuelCutRule::NonPositiveTorque => 0.0,
        }
    }

    /// The name used in scenario files and outputs.
    pub fn as_str(self) -> &'static str {
        match self {
            FuelCutRule::ClosedThrottle => "closed_throttle",
            FuelCutRule::NonPositiveTorque => "non_positive_torque",
        }
    }
}

/// Fuel rate at engine torque `t` on the fuel map cut `fuel` (torque axis from 0), kg/s.
/// Where the fuel may be cut (`cut_off`): 0 at `t ≤ t_cut` (the cut-off torque, ≤ 0), the
/// Willans line `ṁ(0)·(t − t_cut)/(0 − t_cut)` between `t_cut` and 0, the map above. Where
/// it may not: the map, its zero-torque rate below 0 (an engine kept fuelled burns at least
/// that).
#[inline(always)]
pub fn fuel_rate(fuel: &impl Curve, cut_off: bool, t_cut: f64, t: f64) -> f64 {
    if cut_off && t <= t_cut {
        0.0
    } else if cut_off && t < 0.0 {
        fuel.at(0.0) * ((t - t_cut) / -t_cut)
    } else {
        fuel.at(t.max(0.0))
    }
}

/// Cost rates at engine torques `t` into `out` (`k < min(t.len(), out.len())`), kg/s:
/// [`fuel_rate`]'s bits where `t[k]` is at most `full_load`, +∞ above it (and for a NaN
/// torque). The search's chunk of candidates at once: the map read by [`Curve::at_each`],
/// the rule applied in vector lanes.
#[inline(always)]
pub fn fuel_rates(
    fuel: &impl Curve,
    cut_off: bool,
    t_cut: f64,
    full_load: f64,
    t: &[f64],
    out: &mut [f64],
) {
    const BLOCK: usize = crate::minimiser::CHUNK;
    let mut x = [0.0; BLOCK];
    let at_zero = if cut_off { fuel.at(0.0) } else { 0.0 };
    for (t, out) in t.chunks(BLOCK).zip(out.chunks_mut(BLOCK)) {
        let m = t.len().min(out.len());
        for k in 0..m {
            x[k] = t[k].max(0.0);
        }
        fuel.at_each(&x[..m], out);
        // `cut_off` is the same for the whole step: one loop each, no test per candidate.
        if cut_off {
            for k in 0..m {
                let t = t[k];
                let willans = at_zero * ((t - t_cut) / -t_cut);
                let rate = if t <= t_cut {
                    0.0
                } else if t < 0.0 {
                    willans
                } else {
                    out[k]
                };
                out[k] = if t <= full_load { rate } else { f64::INFINITY };
            }
        } else {
            for k in 0..m {
                out[k] = if t[k] <= full_load {
                    out[k]
                } else {
                    f64::INFINITY
                };
            }
        }
    }
}

/// The alternator side of a step, from its current to the engine torque.
#[derive(Clone, Copy, Debug)]
pub struct AltToEngine {
    /// Electrical power `U_bus·I`, W.
    pub p_alt_e: f64,
    /// Mechanical power, W.
    pub p_alt_m: f64,
    /// Alternator torque, N·m.
    pub t_alt: f64,
    /// Engine torque, N·m.
    pub t_ice: f64,
    /// Brake power, W.
    pub p_brake: f64,
}

/// The torque factor of alternator current `i`, `a = ρ·I/(η(I)·ω_alt)` (0 at `I ≤ 0`),
/// N·m/V: the engine torque the alternator's current takes per volt of the map's voltage,
/// `T_ice = T_ps + ρ·P_drag/ω_alt + a·U_map + (ρ/ω_alt)·I·(U_bus − U_map)` (the search's
/// form; [`alternator_to_engine`] rounds in another order). `eta` is the alternator map
/// cut at the step's speed.
#[inline(always)]
pub fn torque_factor(eta: &impl Curve, rho: f64, omega_alt: f64, i: f64) -> f64 {
    if i > 0.0 {
        rho * i / (eta.at(i) * omega_alt)
    } else {
        0.0
    }
}

/// [`torque_factor`] at each current of `i` into `out` (`k < min(i.len(), out.len())`),
/// the same bits: the map read by [`Curve::at_each`], the quotient in vector lanes.
#[inline(always)]
pub fn torque_factors(eta: &impl Curve, rho: f64, omega_alt: f64, i: &[f64], out: &mut [f64]) {
    eta.at_each(i, out);
    for (o, &i) in out.iter_mut().zip(i) {
        *o = if i > 0.0 {
            rho * i / (*o * omega_alt)
        } else {
            0.0
        };
    }
}

/// `P_e = U_bus·I`, `P_m = P_drag + U_map·I/η + (U_bus − U_map)·I` (drag only at `I = 0`),
/// `T_alt = P_m/ω_alt`, then the engine torque and brake power from [`shaft`]: the one place
/// both electric structures turn an alternator current into engine torque. The map's
/// efficiency `η(ω, I)` holds at its voltage `U_map`; the losses `U_map·I·(1/η − 1)` depend
/// on current and speed, not on the output voltage, so at the actual bus voltage the
/// mechanical power is the electrical power plus those losses.
#[inline(always)]
pub fn alternator_to_engine(
    view: &StepView,
    inv_omega_alt: f64,
    i_alt: f64,
    eta: f64,
    u_bus: f64,
) -> AltToEngine {
    let s = view.step;
    let p_alt_e = u_bus * i_alt;
    let p_alt_m = if i_alt > 0.0 {
        s.p_alt_drag_w + view.u_alt_map * i_alt / eta + (u_bus - view.u_alt_map) * i_alt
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
pub fn shaft(s: &DriveStep, rho_t_alt: f64) -> (f64, f64) {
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

/// [`shaft`]'s torque rule with the step's tests made once, for the searches' lean nets.
#[derive(Clone, Copy, Debug)]
pub struct LeanShaft {
    t_ps: f64,
    t_ice_min: f64,
    open: bool,
    brake_clamp: bool,
}

impl LeanShaft {
    /// The rule of step `s`.
    #[inline(always)]
    pub fn of(s: &DriveStep) -> Self {
        LeanShaft {
            t_ps: s.t_ps,
            t_ice_min: s.t_ice_min,
            open: s.clutch == Clutch::Open,
            brake_clamp: s.clutch == Clutch::Closed && s.t_ps < 0.0,
        }
    }

    /// `T_ice` for an alternator load `rho_t_alt = ρ·T_alt` at the engine shaft, N·m:
    /// [`shaft`]'s torque, bit for bit.
    #[inline(always)]
    pub fn torque(&self, rho_t_alt: f64) -> f64 {
        let demand = self.t_ps + rho_t_alt;
        if self.open {
            rho_t_alt
        } else if self.brake_clamp && demand < self.t_ice_min {
            self.t_ice_min
        } else {
            demand
        }
    }
}

/// Gearbox and clutch losses, W, for the torque `t_shaft` the engine side puts on the
/// primary shaft.
#[inline]
pub fn drivetrain_losses(s: &DriveStep, t_shaft: f64) -> (f64, f64) {
    match s.clutch {
        Clutch::Open => (0.0, 0.0),
        _ if t_shaft >= 0.0 => (
            t_shaft * s.omega_in * (1.0 - s.eta_gb),
            t_shaft * (s.omega_ice - s.omega_in),
        ),
        _ => (-t_shaft * s.omega_ice * (1.0 / s.eta_gb - 1.0), 0.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::{AxisRef, Uniform};

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(1000))]
        /// [`fuel_rates`] gives [`fuel_rate`]'s bits below full load and +∞ above it (and
        /// for NaN), with the cut-off on and off, torques below the cut-off torque, on the
        /// Willans line, on the map and past full load, over lengths that cross its block.
        #[test]
        fn fuel_rates_is_fuel_rate_for_each_torque(
            ts in proptest::collection::vec(
                proptest::prop_oneof![
                    -40.0f64..200.0,
                    proptest::strategy::Just(-12.0),
                    proptest::strategy::Just(0.0),
                    proptest::strategy::Just(150.0),
                    proptest::strategy::Just(f64::NAN),
                    proptest::strategy::Just(f64::INFINITY),
                ],
                0..80,
            ),
            cut_off in proptest::bool::ANY,
            even in proptest::bool::ANY,
        ) {
            let nodes = [0.0, 40.0, 80.0, 120.0, 160.0];
            let fuel = [2.0e-4, 6.0e-4, 1.1e-3, 1.7e-3, 2.4e-3];
            let uniform = even.then(|| Uniform::new(0.0, 40.0, 5));
            let cut = Cut { axis: AxisRef { nodes: &nodes, uniform }, values: &fuel };
            let (t_cut, full_load) = (-12.0, 150.0);
            let mut out = [f64::NAN; 80];
            fuel_rates(&cut, cut_off, t_cut, full_load, &ts, &mut out);
            for (k, &t) in ts.iter().enumerate() {
                let want = if t <= full_load {
                    fuel_rate(&cut, cut_off, t_cut, t)
                } else {
                    f64::INFINITY
                };
                proptest::prop_assert_eq!(out[k].to_bits(), want.to_bits(), "t = {}", t);
            }
            proptest::prop_assert!(out[ts.len()..].iter().all(|o| o.is_nan()));
        }
    }
}
