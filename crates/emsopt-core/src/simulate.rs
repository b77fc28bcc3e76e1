//! The books of a forward simulation: [`Totals`], the energies and fuel summed over a run,
//! and what is computed from them (the balance residual, the chain factor, the corrected
//! fuel); [`StopBooks`], what start-stop did, and [`as_run`], a step as a stopped engine ran
//! it. The loops that fill them are each case's: `case1::simulate` and `case2::simulate`.

use crate::drive::{DriveStep, StartStop};
use crate::step::Clutch;
use emsopt_controller::start_stop::EngineMode;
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

    pub(crate) fn add_drivetrain(&mut self, s: &DriveStep, t_ice: f64, fuel_rate: f64, lhv: f64) {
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

    pub(crate) fn add_bus(&mut self, s: &DriveStep, f: &crate::flows::BusFlows, lhv: f64) {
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
}

/// What start-stop did over a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct StopBooks {
    /// Times the engine stopped.
    pub stops: usize,
    /// Time with the engine stopped, s (a crank step's less its cranking time).
    pub engine_off_s: f64,
    /// Energy the starter drew, `U_bat·I_crank·t_crank` at the step's mean bus voltage, J.
    pub cranking_j: f64,
    /// The lowest bus voltage of a cranking, V (`None`: no cranking).
    pub min_cranking_voltage_v: Option<f64>,
}

impl StopBooks {
    pub(crate) fn add(
        &mut self,
        ss: &StartStop,
        s: &DriveStep,
        u_bat: f64,
        mode: EngineMode,
        was_stopped: bool,
        u_crank: Option<f64>,
    ) {
        if mode.is_stopped() && !was_stopped {
            self.stops += 1;
        }
        match mode {
            EngineMode::Running => {}
            EngineMode::Off => self.engine_off_s += s.dt_s,
            EngineMode::Crank => {
                self.engine_off_s += s.dt_s - ss.crank_duration_s;
                self.cranking_j += u_bat * ss.crank_current_a * ss.crank_duration_s;
                if let Some(u) = u_crank {
                    self.min_cranking_voltage_v =
                        Some(self.min_cranking_voltage_v.map_or(u, |m| m.min(u)));
                }
            }
        }
    }
}

/// The engine's state along a simulation under start-stop, what both cases' loops carry from
/// step to step: whether the engine was stopped at the step's start, whether it has been
/// restarted in this standstill, and the books of what start-stop did.
#[derive(Clone, Copy, Debug)]
pub(crate) struct EngineTrack {
    /// The engine stopped at the step's start.
    pub(crate) stopped: bool,
    /// The engine restarted in this standstill.
    pub(crate) cranked: bool,
    /// The books, with start-stop on.
    pub(crate) books: Option<StopBooks>,
}

impl EngineTrack {
    /// The state a run starts from on `drive`.
    pub(crate) fn new(drive: &crate::drive::Drive, stopped: bool, cranked: bool) -> Self {
        EngineTrack {
            stopped,
            cranked,
            books: drive.start_stop.map(|_| StopBooks::default()),
        }
    }

    /// Before step `k`: a standstill ended forgets its restart; what the step may do with
    /// the engine (`None`: it runs).
    #[inline]
    pub(crate) fn may_stop(
        &mut self,
        drive: &crate::drive::Drive,
        k: usize,
    ) -> Option<(StartStop, crate::drive::Standstill)> {
        if drive.standstill(k).is_none() {
            self.cranked = false;
        }
        drive.may_stop(k, self.cranked)
    }

    /// After step `s` ran the engine as `engine` at bus voltage `u_bat`: the books (with the
    /// cranking voltage, computed only for a crank) and the state the next step starts from.
    #[inline]
    pub(crate) fn ran(
        &mut self,
        drive: &crate::drive::Drive,
        s: &DriveStep,
        u_bat: f64,
        engine: EngineMode,
        cranking_voltage: impl FnOnce(&StartStop) -> Option<f64>,
    ) {
        if let (Some(b), Some(ss)) = (self.books.as_mut(), drive.start_stop.as_ref()) {
            let u_crank = (engine == EngineMode::Crank)
                .then(|| cranking_voltage(ss))
                .flatten();
            b.add(ss, s, u_bat, engine, self.stopped, u_crank);
        }
        self.stopped = engine == EngineMode::Off;
        self.cranked |= engine == EngineMode::Crank;
    }
}

/// A step's drive as the engine ran it: stopped, the engine and alternator do not turn.
pub fn as_run(s: &DriveStep, engine: EngineMode) -> DriveStep {
    match engine {
        EngineMode::Running => *s,
        EngineMode::Off | EngineMode::Crank => DriveStep {
            clutch: Clutch::Open,
            omega_ice: 0.0,
            omega_alt: 0.0,
            i_alt_max: 0.0,
            p_alt_drag_w: 0.0,
            t_ice_min: 0.0,
            t_ice_max: 0.0,
            ..*s
        },
    }
}
