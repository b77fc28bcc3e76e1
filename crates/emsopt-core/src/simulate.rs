//! The forward simulation: at every step the strategy chooses, the plant answers, the
//! state moves on; totals always, the per-step history when asked for.
//!
//! The loop allocates nothing when no history is kept (the history vector is sized once
//! before the loop when it is).

use crate::case1::SingleFlows;
use crate::case1::{SingleController, SingleDecision};
use crate::case2::DualFlows;
use crate::case2::{DualController, DualDecision};
use crate::drive::DriveStep;
use crate::dual::Dual;
use crate::error::{Error, Result};
use crate::single::Single;
use serde::Serialize;

/// Energies over a run, J, and the figures derived from them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Totals {
    /// Duration, s.
    pub duration_s: f64,
    /// Distance, m.
    pub distance_m: f64,
    /// Fuel mass, kg.
    pub fuel_kg: f64,
    /// Fuel energy `Q_lhv·m_fuel`.
    pub fuel_j: f64,
    /// What the energy management minimised, `Σ (ṁ_fuel + Σ_i w_i·ṁ_i)·Δt`, kg: the fuel
    /// mass when no pollutant is priced.
    pub cost_kg: f64,
    /// HC, CO and NOx masses, kg (zeros when the engine has no pollutant maps).
    pub emissions_kg: [f64; 3],
    /// Engine output `Σ T_ice·ω_ice·Δt` (negative parts: engine dragged).
    pub engine_out_j: f64,
    /// Engine output while fuelled and delivering torque.
    pub engine_out_fuelled_j: f64,
    /// Fuel energy burnt while delivering torque.
    pub fuel_fuelled_j: f64,
    /// Net wheel energy `Σ F_w·v̄·Δt` (traction minus braking demand).
    pub wheel_j: f64,
    /// Friction-brake energy.
    pub brake_j: f64,
    /// Gearbox loss.
    pub gearbox_loss_j: f64,
    /// Clutch slip loss.
    pub clutch_loss_j: f64,
    /// Alternator electrical output.
    pub alternator_e_j: f64,
    /// Alternator mechanical input.
    pub alternator_m_j: f64,
    /// Alternator electrical output while the fuel was cut (braking energy recovered).
    pub alternator_e_cut_j: f64,
    /// Battery ohmic loss `Σ R_0·I²·Δt`.
    pub battery_loss_j: f64,
    /// Energy into the battery's polarisation branch `Σ Ū_p·I·Δt`: dissipated in `R_p`, or
    /// held in its capacitance at the end (0 without a branch).
    pub battery_polarisation_j: f64,
    /// Battery charging loss to coulombic inefficiency `Σ U_oc·(1 − η_coul)·(−I_bat)·Δt`
    /// over the charging steps.
    pub battery_coulombic_loss_j: f64,
    /// Charge put in but not stored (coulombic inefficiency), A·s.
    pub battery_charge_lost_as: f64,
    /// Load energy at the bus.
    pub loads_j: f64,
    /// Change of the battery's inner (chemical) energy `Σ −U_oc·I_stored·Δt` (the charge
    /// stored, `η_coul·I_bat` when charging).
    pub battery_inner_j: f64,
    /// Change of the supercapacitor's stored energy `Σ −Ū_c·I_sc·Δt` with `Ū_c` the
    /// mid-step voltage, which equals `½·C·(U_c(T)² − U_c(0)²)` to rounding (case 2).
    pub supercap_j: f64,
    /// Supercapacitor and DC/DC losses (case 2).
    pub supercap_dcdc_loss_j: f64,
    /// DC/DC input energy (case 2).
    pub dcdc_in_j: f64,
    /// DC/DC input energy while the fuel was cut (the supercapacitor filled from braking).
    pub dcdc_in_cut_j: f64,
}

impl Totals {
    /// Engine losses `E_fuel − E_engine,out`.
    pub fn engine_loss_j(&self) -> f64 {
        self.fuel_j - self.engine_out_j
    }

    /// `E_engine,out − (wheel + brakes + gearbox + clutch + alternator losses + battery
    /// loss + loads + stored-energy change)`: zero when the books close.
    pub fn balance_residual_j(&self) -> f64 {
        self.engine_out_j
            - (self.wheel_j
                + self.brake_j
                + self.gearbox_loss_j
                + self.clutch_loss_j
                + (self.alternator_m_j - self.alternator_e_j)
                + self.battery_loss_j
                + self.battery_polarisation_j
                + self.battery_coulombic_loss_j
                + self.supercap_dcdc_loss_j
                + self.loads_j
                + self.battery_inner_j
                + self.supercap_j)
    }

    /// Mean efficiency of the engine while fuelled and delivering torque.
    pub fn engine_efficiency(&self) -> f64 {
        if self.fuel_fuelled_j > 0.0 {
            self.engine_out_fuelled_j / self.fuel_fuelled_j
        } else {
            0.3
        }
    }

    /// Mean alternator efficiency.
    pub fn alternator_efficiency(&self) -> f64 {
        if self.alternator_m_j > 0.0 {
            self.alternator_e_j / self.alternator_m_j
        } else {
            0.6
        }
    }

    /// Fuel price of stored energy along the run's own mean chain,
    /// `1 / (η̄_ice·η̄_alt)`, –: what a joule stored costs in fuel joules when produced
    /// at the run's average engine and alternator efficiencies.
    pub fn chain_factor(&self) -> f64 {
        1.0 / (self.engine_efficiency() * self.alternator_efficiency())
    }

    /// Fuel corrected for the net change of stored energy, kg:
    /// `m_corr = m_fuel − s·ΔE_stored / Q_lhv`, with `s` the fuel price of a joule stored
    /// (an equivalence factor). `lhv` in J/kg.
    pub fn corrected_fuel_kg(&self, s: f64, lhv: f64) -> f64 {
        self.fuel_kg - s * (self.battery_inner_j + self.supercap_j) / lhv
    }

    /// Fuel corrected with each store's energy at its own price, kg:
    /// `m_corr = m_fuel − (s_bat·ΔE_bat + s_sc·ΔE_sc) / Q_lhv`.
    pub fn corrected_fuel_each_kg(&self, s_battery: f64, s_supercap: f64, lhv: f64) -> f64 {
        self.fuel_kg - (s_battery * self.battery_inner_j + s_supercap * self.supercap_j) / lhv
    }

    fn add_drivetrain(&mut self, s: &DriveStep, t_ice: f64, fuel_rate: f64, lhv: f64) {
        let dt = s.dt_s;
        let p_ice = t_ice * s.omega_ice;
        self.duration_s += dt;
        self.distance_m += s.speed_mps * dt;
        self.fuel_kg += fuel_rate * dt;
        self.fuel_j += lhv * fuel_rate * dt;
        self.engine_out_j += p_ice * dt;
        if fuel_rate > 0.0 && p_ice > 0.0 {
            self.engine_out_fuelled_j += p_ice * dt;
            self.fuel_fuelled_j += lhv * fuel_rate * dt;
        }
        self.wheel_j += s.wheel_power_w * dt;
    }

    fn add_bus(&mut self, s: &DriveStep, f: &crate::flows::BusFlows, lhv: f64) {
        let dt = s.dt_s;
        self.add_drivetrain(s, f.t_ice, f.fuel_rate, lhv);
        self.cost_kg += f.cost_rate * dt;
        for (m, rate) in self.emissions_kg.iter_mut().zip(f.emissions) {
            *m += rate * dt;
        }
        self.brake_j += f.p_brake * dt;
        self.gearbox_loss_j += f.p_gb_loss * dt;
        self.clutch_loss_j += f.p_clutch_loss * dt;
        self.alternator_e_j += f.p_alt_e * dt;
        self.alternator_m_j += f.p_alt_m * dt;
        if f.fuel_rate == 0.0 {
            self.alternator_e_cut_j += f.p_alt_e * dt;
        }
        self.battery_loss_j += f.p_bat_loss * dt;
        self.battery_polarisation_j += f.p_pol * dt;
        self.loads_j += f.p_loads * dt;
        self.battery_inner_j += -f.u_oc * f.i_stored * dt;
        self.battery_coulombic_loss_j += f.u_oc * (f.i_stored - f.i_bat) * dt;
        self.battery_charge_lost_as += (f.i_stored - f.i_bat) * dt;
    }

    fn add1(&mut self, s: &DriveStep, f: &SingleFlows, lhv: f64) {
        self.add_bus(s, &f.bus(), lhv);
    }

    fn add2(&mut self, s: &DriveStep, f: &DualFlows, lhv: f64) {
        let dt = s.dt_s;
        self.add_bus(s, &f.bus(), lhv);
        // The mid-step voltage: exactly ½·C·(U_c,next² − U_c²) for the step's constant current.
        self.supercap_j += -(0.5 * (f.u_c + f.u_c_next)) * f.i_sc * dt;
        self.supercap_dcdc_loss_j += (f.p_sc_loss + f.p_dc_in - f.p_dc_out) * dt;
        self.dcdc_in_j += f.p_dc_in * dt;
        if f.fuel_rate == 0.0 {
            self.dcdc_in_cut_j += f.p_dc_in * dt;
        }
    }
}

/// One recorded step of a case-1 run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SingleRecord {
    /// SOC at the start of the step.
    pub soc: f64,
    /// The strategy's decision.
    pub decision: SingleDecision,
    /// The plant's flows.
    pub flows: SingleFlows,
}

/// A finished case-1 run.
#[derive(Clone, Debug, PartialEq)]
pub struct SingleRun {
    /// Totals.
    pub totals: Totals,
    /// Initial SOC, fraction.
    pub soc_start: f64,
    /// Final SOC, fraction.
    pub soc_end: f64,
    /// Per-step records, when kept.
    pub history: Option<Vec<SingleRecord>>,
}

impl SingleRun {
    /// `SOC(T) − SOC(0)`, fraction.
    pub fn delta_soc(&self) -> f64 {
        self.soc_end - self.soc_start
    }
}

/// Runs `ctrl` over the drive from `soc0`. `name` only labels errors.
pub fn simulate_single<C: SingleController + ?Sized>(
    net: Single,
    ctrl: &mut C,
    soc0: f64,
    keep_history: bool,
    name: &str,
) -> Result<SingleRun> {
    let lhv = net.drive.lhv_j_per_kg;
    let mut history = keep_history.then(|| Vec::with_capacity(net.len()));
    let mut totals = Totals::default();
    let mut soc = soc0;
    // The battery's polarisation, relaxed at the start.
    let mut u_p = [0.0; crate::battery::BRANCHES];
    // The previous step's alternator current, for the rate limit (free at the first step).
    let mut i_prev: Option<f64> = None;
    for k in 0..net.len() {
        let p = net.point_at(k, soc, u_p);
        let p = i_prev.map_or(p, |i| p.after(i));
        let s = p.view.step;
        let fail = |e: crate::flows::Infeasible| Error::NoAdmissibleControl {
            time_s: s.time_s,
            soc,
            strategy: name.to_string(),
            problem: format!(
                "{e} (SOC {:.3} %, loads {:.1} W + {:.1} A, alternator limit {:.1} A)",
                soc * 100.0,
                p.p_loads,
                p.i_loads,
                s.i_alt_max
            ),
        };
        let (d, f) = crate::cpu::single_closed_loop_step(ctrl, &p).map_err(fail)?;
        totals.add1(s, &f, lhv);
        if let Some(h) = history.as_mut() {
            h.push(SingleRecord {
                soc,
                decision: d,
                flows: f,
            });
        }
        soc = f.soc_next;
        u_p = f.u_p_next;
        i_prev = Some(f.i_alt);
    }
    Ok(SingleRun {
        totals,
        soc_start: soc0,
        soc_end: soc,
        history,
    })
}

/// One recorded step of a case-2 run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DualRecord {
    /// SOC at the start of the step.
    pub soc: f64,
    /// U_c at the start of the step, V.
    pub u_c: f64,
    /// The strategy's decision.
    pub decision: DualDecision,
    /// The plant's flows.
    pub flows: DualFlows,
}

/// A finished case-2 run.
#[derive(Clone, Debug, PartialEq)]
pub struct DualRun {
    /// Totals (with the supercapacitor terms).
    pub totals: Totals,
    /// Initial SOC, fraction.
    pub soc_start: f64,
    /// Final SOC, fraction.
    pub soc_end: f64,
    /// Initial U_c, V.
    pub u_c_start: f64,
    /// Final U_c, V.
    pub u_c_end: f64,
    /// The last step's alternator current, A (`None` for an empty range).
    pub i_alt_end: Option<f64>,
    /// The voltages across the battery's polarisation branches at the end, V (0 without).
    pub u_p_end: crate::battery::PolarisationState,
    /// Time with U_c at or outside the operating band's limits (within 1 mV), s.
    pub time_at_limits_s: f64,
    /// Per-step records, when kept.
    pub history: Option<Vec<DualRecord>>,
}

impl DualRun {
    /// `SOC(T) − SOC(0)`, fraction.
    pub fn delta_soc(&self) -> f64 {
        self.soc_end - self.soc_start
    }

    /// `U_c(T) − U_c(0)`, V.
    pub fn delta_u_c(&self) -> f64 {
        self.u_c_end - self.u_c_start
    }
}

/// Runs a case-2 strategy from `soc0` and `u_c0`. `name` only labels errors.
pub fn simulate_dual<C: DualController + ?Sized>(
    net: Dual,
    ctrl: &mut C,
    soc0: f64,
    u_c0: f64,
    keep_history: bool,
    name: &str,
) -> Result<DualRun> {
    simulate_dual_range(
        net,
        ctrl,
        0..net.len(),
        (soc0, u_c0, None, [0.0; crate::battery::BRANCHES]),
        keep_history,
        name,
    )
}

/// [`simulate_dual`] over the steps `range` only, starting there from `(SOC, U_c, the previous
/// step's alternator current, U_p)` (`None`: free, as at the cycle's start; it matters only
/// with a rate limit; `U_p` the battery's polarisation, 0 at the cycle's start).
pub fn simulate_dual_range<C: DualController + ?Sized>(
    net: Dual,
    ctrl: &mut C,
    range: std::ops::Range<usize>,
    start: (f64, f64, Option<f64>, crate::battery::PolarisationState),
    keep_history: bool,
    name: &str,
) -> Result<DualRun> {
    let (soc0, u_c0, i_alt_prev, mut u_p) = start;
    let lhv = net.drive.lhv_j_per_kg;
    let mut history = keep_history.then(|| Vec::with_capacity(range.len()));
    let mut totals = Totals::default();
    let (mut soc, mut u_c) = (soc0, u_c0);
    let mut at_limits = 0.0;
    let sc = net.supercap;
    // The previous step's alternator current, for the rate limit.
    let mut i_prev = i_alt_prev;
    for k in range.start..range.end.min(net.len()) {
        let p = net.point_at(k, soc, u_c, u_p);
        let p = i_prev.map_or(p, |i| p.after(i));
        let s = p.view.step;
        let fail = |e: crate::flows::Infeasible| {
            Error::NoAdmissibleControl {
            time_s: s.time_s,
            soc,
            strategy: name.to_string(),
            problem: format!(
                "{e} (SOC {:.3} %, U_c {:.3} V, eSC {:.1} W + {:.1} A, aux {:.1} W + {:.1} A, alternator limit {:.1} A)",
                soc * 100.0,
                u_c,
                s.p_esc_w,
                s.i_esc,
                s.p_aux_w,
                s.i_aux,
                s.i_alt_max
            ),
        }
        };
        let (d, f) = crate::cpu::dual_closed_loop_step(ctrl, &p).map_err(fail)?;
        totals.add2(s, &f, lhv);
        if u_c <= sc.voltage_min_v + 1e-3 || u_c >= sc.voltage_max_v - 1e-3 {
            at_limits += s.dt_s;
        }
        if let Some(h) = history.as_mut() {
            h.push(DualRecord {
                soc,
                u_c,
                decision: d,
                flows: f,
            });
        }
        soc = f.soc_next;
        i_prev = Some(f.i_alt);
        u_c = f.u_c_next;
        u_p = f.u_p_next;
    }
    Ok(DualRun {
        totals,
        soc_start: soc0,
        soc_end: soc,
        u_c_start: u_c0,
        u_c_end: u_c,
        i_alt_end: i_prev,
        u_p_end: u_p,
        time_at_limits_s: at_limits,
        history,
    })
}
