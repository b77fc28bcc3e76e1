//! The scalar arithmetic of the Hamiltonians, shared bit for bit by every search:
//!
//! - case 1 (spec (23)): `H = Q_lhv·ṁ_fuel − (λ1/Q_bat)·I_stored`, W;
//! - case 2 (spec (34)): `H_a = Q_lhv·ṁ_fuel − (λ1/Q_bat)·I_stored − (λ2/C_sc)·I_sc + λd·Θ`, W;
//!
//! with `I_stored` the current that moves the charge (`I_bat` discharging, `η_coul·I_bat`
//! charging), so `λ1·dSOC/dt = −(λ1/Q_bat)·I_stored`.
//! - the equivalence factor `s1 = −λ1/(U_oc·Q_bat)` (45).
//!
//! Each case's Hamiltonian of its flows is the case's (`case1::hamiltonian_single`,
//! `case2::hamiltonian_dual`); this module imports neither.

/// `H = Q_lhv·ṁ − (λ1/Q)·I_stored`, W, from the fuel rate (kg/s), the current that moves
/// the stored charge (A, positive discharging: `I_bat`, or `η_coul·I_bat` charging) and
/// `λ1/Q_bat` (V).
#[inline(always)]
pub fn h_single(fuel_rate: f64, i_bat: f64, lambda_per_q: f64, lhv: f64) -> f64 {
    lhv * fuel_rate - lambda_per_q * i_bat
}

/// `H_a` of case 2, W: `l1q = λ1/Q_bat` (V), `l2c = λ2/C_sc` (V), `pen = λd·Θ(U_c)` (W).
#[inline(always)]
pub fn h_dual(fuel: f64, i_bat: f64, i_sc: f64, l1q: f64, l2c: f64, pen: f64, lhv: f64) -> f64 {
    lhv * fuel - l1q * i_bat - l2c * i_sc + pen
}

/// The co-states of case study 2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Costates {
    /// λ1 (battery), J.
    pub lambda1: f64,
    /// λ2 (supercapacitor), J/V.
    pub lambda2: f64,
    /// λd, weight of the penalty Θ, W/V².
    pub lambda_d: f64,
}

/// `λ1 = −s1·U_oc·Q`, J, for an equivalence factor `s1` at open-circuit voltage `u_oc`.
#[inline]
pub fn lambda_from_s(s1: f64, u_oc: f64, capacity_as: f64) -> f64 {
    -s1 * u_oc * capacity_as
}

/// `s1 = −λ1 / (U_oc·Q)`.
#[inline]
pub fn s_from_lambda(lambda1: f64, u_oc: f64, capacity_as: f64) -> f64 {
    -lambda1 / (u_oc * capacity_as)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equivalence_factor_round_trips_and_prices_the_battery() {
        let l = lambda_from_s(3.2, 12.8, 70.0 * 3600.0);
        assert!((s_from_lambda(l, 12.8, 70.0 * 3600.0) - 3.2).abs() < 1e-12);
        // H = P_fuel + s·U_oc·I_bat: discharging 10 A at s = 3 costs 3·12.8·10 W.
        let h = h_single(0.0, 10.0, l / (70.0 * 3600.0), 43e6);
        assert!((h - 3.2 * 12.8 * 10.0).abs() < 1e-9);
        assert_eq!(h_dual(1e-3, 0.0, 0.0, 0.0, 0.0, 5.0, 43e6), 43e3 + 5.0);
    }
}
