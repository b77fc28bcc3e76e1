//! The checks that need more than one section: the size bounds every grid and table is held
//! to before anything is allocated ([`check_sizes`]), the strategies' settings and gains.

use super::StrategiesSection;
use crate::error::{Error, Result};
use emsopt_core::error::Number;
use emsopt_core::lambda_control::PiGains;
use emsopt_core::strategy::Strategy;

/// Most candidates of the 1-D search and of DP1's control grid: 10 001 (0.015 A steps over
/// 150 A); the per-step cost grows linearly (about 15 µs a step at this bound).
pub const MAX_GRID_POINTS: usize = 10_001;
/// Most golden-section refinements of the 1-D search (60 already reach machine precision).
pub const MAX_REFINE_ITERATIONS: usize = 200;
/// Most shooting trials (each is one pass over the cycle).
pub const MAX_SHOOTING_EVALUATIONS: usize = 1_000;
/// Largest DP cost-to-go table, bytes (4 GiB).
pub const MAX_DP_TABLE_BYTES: f64 = 4.0 * (1u64 << 30) as f64;
/// Most DP stage evaluations (about 15 ns each on one core: 1e11 is about 25 min).
pub const MAX_DP_EVALUATIONS: f64 = 1e11;
/// Largest search cache (per step and candidate, 8 B), bytes (1 GiB).
pub const MAX_CACHE_BYTES: f64 = (1u64 << 30) as f64;

/// Every size a user can set, checked against its bound before anything is allocated; the
/// error names the key, the value, the bound and what the value would cost.
pub(crate) fn check_sizes(
    label: &str,
    st: &StrategiesSection,
    steps: usize,
    rate_limited: bool,
) -> Result<()> {
    let err = |problem: String| {
        Err(Error::Scenario {
            path: label.into(),
            problem,
        })
    };
    let n = steps as f64;
    let range = |key: &str, v: usize, lo: usize, hi: usize, what: &str| -> Result<()> {
        if v < lo || v > hi {
            return err(format!("{key} = {v}: must lie within {lo}..={hi} ({what})"));
        }
        Ok(())
    };
    let g = st.grid.points;
    range(
        "strategies.grid.points",
        g,
        2,
        MAX_GRID_POINTS,
        "candidate currents per step, both bounds included",
    )?;
    range(
        "strategies.dp.control_points",
        st.dp.control_points,
        2,
        MAX_GRID_POINTS,
        "candidate currents per step",
    )?;
    let dp1_cache = st.runs(Strategy::DP1) && !rate_limited;
    for (key, points) in [
        ("strategies.grid.points", g),
        (
            "strategies.dp.control_points",
            if dp1_cache { st.dp.control_points } else { 0 },
        ),
    ] {
        let cache = n * points as f64 * 8.0;
        if cache > MAX_CACHE_BYTES {
            return err(format!(
                "{key} = {points}: its search cache would take {:.2} GiB for {steps} steps (at most 1 GiB); use fewer points or a coarser time_step_s",
                cache / (1u64 << 30) as f64
            ));
        }
    }
    range(
        "strategies.grid.refine_iterations",
        st.grid.refine_iterations,
        0,
        MAX_REFINE_ITERATIONS,
        "60 reach machine precision",
    )?;
    for (key, v) in [
        ("strategies.grid2.alt_points", st.grid2.alt_points),
        ("strategies.grid2.dc_points", st.grid2.dc_points),
    ] {
        range(
            key,
            v,
            2,
            emsopt_core::minimiser::MAX_AXIS_POINTS,
            "the 2-D search's per-step tables live on the stack",
        )?;
    }
    for (key, v) in [
        ("strategies.opti1.max_evaluations", st.opti1.max_evaluations),
        (
            "strategies.opti2.max_s1_evaluations",
            st.opti2.max_s1_evaluations,
        ),
        (
            "strategies.opti2.max_s2_evaluations",
            st.opti2.max_s2_evaluations,
        ),
    ] {
        range(
            key,
            v,
            1,
            MAX_SHOOTING_EVALUATIONS,
            "each trial is a pass over the cycle",
        )?;
    }
    range(
        "strategies.opti1.envelope_passes",
        st.opti1.envelope_passes,
        0,
        MAX_SHOOTING_EVALUATIONS,
        "each is a pass over the cycle",
    )?;
    let dp = &st.dp;
    range(
        "strategies.dp.soc_points",
        dp.soc_points,
        3,
        usize::MAX,
        "SOC grid points",
    )?;
    let d2 = &st.dp2;
    for (key, v, lo) in [
        ("strategies.dp2.soc_points", d2.soc_points, 3),
        ("strategies.dp2.u_c_points", d2.u_c_points, 3),
        ("strategies.dp2.alt_points", d2.alt_points, 2),
        ("strategies.dp2.dc_points", d2.dc_points, 2),
    ] {
        range(key, v, lo, usize::MAX, "grid points")?;
    }
    let gib = |b: f64| b / (1u64 << 30) as f64;
    // What a DP costs is checked when it runs (a long trip without DP must not be refused
    // for the DP grids); under a rate limit DP1 runs over SOC × current ([strategies.dp_rate],
    // checked by its own settings).
    for (keys, states, controls, active) in [
        (
            "strategies.dp.soc_points × control_points",
            dp.soc_points as f64,
            dp.control_points as f64,
            st.runs(Strategy::DP1) && !rate_limited,
        ),
        (
            "strategies.dp2.soc_points × u_c_points × alt_points × dc_points",
            (d2.soc_points * d2.u_c_points) as f64,
            (d2.alt_points * d2.dc_points) as f64,
            st.runs(Strategy::DP2),
        ),
    ] {
        if !active {
            continue;
        }
        let bytes = (n + 1.0) * states * 8.0;
        let evaluations = n * states * controls;
        if bytes > MAX_DP_TABLE_BYTES {
            return err(format!(
                "{keys}: the cost-to-go table would take {:.1} GiB for {steps} steps (at most {:.0} GiB); use a coarser grid",
                gib(bytes),
                gib(MAX_DP_TABLE_BYTES)
            ));
        }
        if evaluations > MAX_DP_EVALUATIONS {
            return err(format!(
                "{keys}: {evaluations:.2e} stage evaluations for {steps} steps, about {:.0} min (at most {MAX_DP_EVALUATIONS:.0e}, about 25 min); use a coarser grid",
                evaluations * 15e-9 / 60.0
            ));
        }
    }
    Ok(())
}

/// A λ-control loop's gains are meaningful only with s0 > 0 (electricity has a positive
/// price) and K_p, K_i ≥ 0 (a negative gain drives the state away from its set point).
/// The list of strategies and the shooting settings, checked before any solve: a list that
/// names at least one strategy, each once; brackets `lo < hi`, finite; tolerances > 0.
pub(super) fn check_strategies(label: &str, st: &StrategiesSection) -> Result<()> {
    let err = |problem: String| {
        Err(Error::Scenario {
            path: label.into(),
            problem,
        })
    };
    if st.run.is_empty() {
        return err(
            "strategies.run = []: name at least one strategy, e.g. [\"BL1\", \"OPTI1\", \"RT1\"] (they are BL1, OPTI1, RT1, DP1, BL2, OPTI2, RT2, DP2)".into(),
        );
    }
    for (i, s) in st.run.iter().enumerate() {
        if st.run[..i].contains(s) {
            return err(format!(
                "strategies.run names {} twice: name each strategy once",
                s.name()
            ));
        }
    }
    for (key, v) in [
        ("strategies.bl1.setpoint_v", st.bl1.setpoint_v),
        ("strategies.bl2.setpoint_v", st.bl2.setpoint_v),
    ] {
        if !(10.0..=16.0).contains(&v) {
            let u = v;
            return err(format!(
                "{key} = {}: must be a bus voltage within 10..=16 V (a 14 V net's regulator set point, e.g. 14.3)",
                Number(u)
            ));
        }
    }
    let o1 = &st.opti1;
    let o2 = &st.opti2;
    for (key, [lo, hi]) in [
        ("strategies.opti1.initial_bracket", o1.initial_bracket),
        ("strategies.opti2.bracket_s1", o2.bracket_s1),
        ("strategies.opti2.bracket_s2", o2.bracket_s2),
    ] {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return err(format!(
                "{key} = [{}, {}]: must be two finite equivalence factors, the lower first (e.g. [2.0, 4.0])",
                Number(lo),
                Number(hi)
            ));
        }
    }
    for (key, v, what) in [
        (
            "strategies.opti1.tolerance_soc_pct",
            o1.tolerance_soc_pct,
            "% SOC, e.g. 0.01",
        ),
        (
            "strategies.opti2.tolerance_soc_pct",
            o2.tolerance_soc_pct,
            "% SOC, e.g. 0.01",
        ),
        (
            "strategies.opti2.tolerance_u_c_v",
            o2.tolerance_u_c_v,
            "V, e.g. 0.01",
        ),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return err(format!(
                "{key} = {}: must be a finite tolerance > 0, {what}",
                Number(v)
            ));
        }
    }
    for (key, v) in [
        ("strategies.opti2.lambda_d", o2.lambda_d),
        ("strategies.opti2.s1_warm_half_width", o2.s1_warm_half_width),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return err(format!("{key} = {}: must be finite and ≥ 0", Number(v)));
        }
    }
    Ok(())
}

pub(super) fn check_gains(label: &str, key: &str, g: PiGains) -> Result<()> {
    for (name, v, ok, rule) in [
        ("s0", g.s0, g.s0 > 0.0, "> 0"),
        ("kp", g.kp, g.kp >= 0.0, "≥ 0"),
        ("ki", g.ki, g.ki >= 0.0, "≥ 0"),
    ] {
        if !(ok && v.is_finite()) {
            return Err(Error::Scenario {
                path: label.into(),
                problem: format!("{key}.{name} = {v}: must be finite and {rule}"),
            });
        }
    }
    Ok(())
}
