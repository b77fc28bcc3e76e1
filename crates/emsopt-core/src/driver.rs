//! A distance-based cycle (VECTO's `<s>`, `<v>`, `<stop>`, `<grad>`) driven into a
//! time-based one by a simple driver: target speeds over distance, stops with their dwell
//! times, and limits on the driver's acceleration and deceleration.
//!
//! The rows give, at distance `s_i` (m, strictly increasing), the target speed `v_i` (m/s)
//! that holds from there to the next row, the time `stop_i` (s) the vehicle stands still at
//! `s_i`, and the grade (fraction) from there on. A row with `v_i = 0` is a stop at `s_i`:
//! its dwell is `stop_i` (> 0 but at the last row), and from it the vehicle sets off towards
//! the next row's target. The driver meets every target as soon as its acceleration
//! `a_acc` allows and brakes at `a_dec` early enough to be at or below every lower target
//! (and at rest at every stop) where it begins: on a distance grid of step `h`,
//!
//! `V_k = min(target_k, √(V_{k+1}² + 2·a_dec·h))` backwards (the braking envelope, 0 at a stop),
//! `v_{k+1} = min(V_{k+1}, √(v_k² + 2·a_acc·h))` forwards from rest,
//!
//! each node reached after `Δt = 2h/(v_k + v_{k+1})` (exact under constant acceleration).
//! It has no look-ahead coasting and no gear-dependent acceleration curve, as VECTO's
//! driver has: it is a documented, configurable simplification, not VECTO's model.

use crate::cycle::{Cycle, MAX_GEAR, MAX_SAMPLES};
use crate::error::{Error, Result};

/// The driver's limits, m/s² (both > 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriverModel {
    /// Strongest acceleration towards a higher target, m/s².
    pub accel_mps2: f64,
    /// Strongest deceleration towards a lower target or a stop, m/s².
    pub decel_mps2: f64,
}

impl Default for DriverModel {
    /// ASSUMED 1.0 m/s² both ways: about a light vehicle's mean acceleration from rest in
    /// WLTP's class 3 and a moderate braking, not VECTO's per-vehicle curves.
    fn default() -> Self {
        DriverModel {
            accel_mps2: 1.0,
            decel_mps2: 1.0,
        }
    }
}

/// One row of a distance-based cycle, SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DistanceRow {
    /// Distance from the start, m.
    pub s_m: f64,
    /// Target speed from here on, m/s (0: a stop here).
    pub v_mps: f64,
    /// Time standing still here, s.
    pub stop_s: f64,
    /// Grade from here on, fraction.
    pub grade: f64,
}

/// Most nodes of the distance grid: beyond it the step grows (a 5000 km trip at 1 m).
const MAX_NODES: usize = 5_000_000;

/// The time-based cycle `name` that `driver` drives from `rows`: samples at every node of a
/// distance grid of about 0.5 m (coarser on trips beyond 2500 km), plus one at the end of
/// every stop's dwell; speeds in m/s, the rows' grades. Errors name the row (0-based) and
/// what is wrong with it.
pub fn drive_distance_cycle(
    name: &str,
    rows: &[DistanceRow],
    driver: DriverModel,
) -> Result<Cycle> {
    let bad = |problem: String| Error::Cycle {
        cycle: name.to_string(),
        problem,
    };
    for (what, a) in [
        ("acceleration", driver.accel_mps2),
        ("deceleration", driver.decel_mps2),
    ] {
        if !(a.is_finite() && a > 0.0 && a <= 10.0) {
            return Err(bad(format!(
                "the driver's {what} {a} m/s² must lie in (0, 10] m/s²"
            )));
        }
    }
    if rows.len() < 2 {
        return Err(bad(format!(
            "{} row(s); a distance-based cycle needs at least 2",
            rows.len()
        )));
    }
    let last = rows.len() - 1;
    for (i, r) in rows.iter().enumerate() {
        if !(r.s_m.is_finite()
            && r.v_mps.is_finite()
            && r.stop_s.is_finite()
            && r.grade.is_finite())
        {
            return Err(bad(format!("row {i}: a value is not a finite number")));
        }
        if i > 0 && r.s_m <= rows[i - 1].s_m {
            return Err(bad(format!(
                "row {i}: distance {} m does not increase (previous {} m)",
                r.s_m,
                rows[i - 1].s_m
            )));
        }
        if r.v_mps < 0.0 || r.v_mps > crate::cycle::MAX_SPEED_MPS {
            return Err(bad(format!(
                "row {i}: target speed {:.3} km/h outside 0..{} km/h",
                r.v_mps * 3.6,
                crate::cycle::MAX_SPEED_MPS * 3.6
            )));
        }
        if r.stop_s < 0.0 {
            return Err(bad(format!(
                "row {i}: stop time {} s is negative",
                r.stop_s
            )));
        }
        if r.stop_s > 0.0 && r.v_mps > 0.0 {
            return Err(bad(format!(
                "row {i}: a stop time of {} s with a target speed of {:.3} km/h; a stop has a target speed of 0",
                r.stop_s,
                r.v_mps * 3.6
            )));
        }
        if r.v_mps == 0.0 && r.stop_s == 0.0 && i != 0 && i != last {
            return Err(bad(format!(
                "row {i}: a target speed of 0 (a stop) needs a stop time > 0; give <stop>, or the speed to drive at"
            )));
        }
    }
    let length = rows[last].s_m - rows[0].s_m;
    let nodes = ((length / 0.5).ceil() as usize).clamp(1, MAX_NODES);
    let h = length / nodes as f64;
    // Each node's row (the one whose stretch it lies in) and whether a stop is there.
    let mut row_of = Vec::with_capacity(nodes + 1);
    let mut stop_at = vec![None; nodes + 1];
    let mut r = 0;
    for k in 0..=nodes {
        let s = rows[0].s_m + h * k as f64;
        while r < last && s >= rows[r + 1].s_m - 1e-9 * length.max(1.0) {
            r += 1;
        }
        row_of.push(r);
    }
    for (i, row) in rows.iter().enumerate() {
        if row.v_mps == 0.0 {
            let k = (((row.s_m - rows[0].s_m) / h).round() as usize).min(nodes);
            stop_at[k] = Some(i);
        }
    }
    // The target at a node: its row's, or beyond a stop row the next row's.
    let target = |k: usize| {
        let i = row_of[k];
        if rows[i].v_mps == 0.0 && i < last {
            rows[i + 1].v_mps
        } else {
            rows[i].v_mps
        }
    };
    let mut envelope = vec![0.0; nodes + 1];
    envelope[nodes] = if stop_at[nodes].is_some() {
        0.0
    } else {
        target(nodes)
    };
    for k in (0..nodes).rev() {
        envelope[k] = if stop_at[k].is_some() {
            0.0
        } else {
            target(k).min((envelope[k + 1] * envelope[k + 1] + 2.0 * driver.decel_mps2 * h).sqrt())
        };
    }
    let samples = nodes + 1 + rows.iter().filter(|r| r.stop_s > 0.0).count();
    if samples > MAX_SAMPLES {
        return Err(bad(format!(
            "{samples} samples after driving it, above the {MAX_SAMPLES} a cycle may have; split the trip"
        )));
    }
    let (mut t, mut v, mut grade) = (
        Vec::with_capacity(samples),
        Vec::with_capacity(samples),
        Vec::with_capacity(samples),
    );
    let mut now = 0.0;
    let mut speed = 0.0f64;
    for k in 0..=nodes {
        if k > 0 {
            let next = envelope[k].min((speed * speed + 2.0 * driver.accel_mps2 * h).sqrt());
            now += 2.0 * h / (speed + next);
            speed = next;
        }
        t.push(now);
        v.push(speed);
        grade.push(rows[row_of[k]].grade);
        if let Some(i) = stop_at[k] {
            if rows[i].stop_s > 0.0 {
                now += rows[i].stop_s;
                t.push(now);
                v.push(0.0);
                grade.push(rows[i].grade);
            }
        }
    }
    Cycle::new(name, t, v, None, Some(grade), MAX_GEAR)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(s_m: f64, v_kmh: f64, stop_s: f64) -> DistanceRow {
        DistanceRow {
            s_m,
            v_mps: v_kmh / 3.6,
            stop_s,
            grade: 0.0,
        }
    }

    /// Rest, 72 km/h over 2 km, a 10 s stop, 36 km/h to the end at rest: the distance is
    /// the rows', the acceleration and deceleration stay within the driver's limits, the
    /// cruise is at the target, the stop lasts its dwell, and the time is the analytic one.
    #[test]
    fn a_trip_with_a_stop_is_driven_within_the_limits() {
        let rows = [
            row(0.0, 0.0, 5.0),
            row(1.0, 72.0, 0.0),
            row(2000.0, 0.0, 10.0),
            row(2001.0, 36.0, 0.0),
            row(3000.0, 0.0, 0.0),
        ];
        let d = DriverModel::default();
        let c = drive_distance_cycle("t", &rows, d).unwrap();
        // Distance by the trapezoid over the samples: the rows' 3000 m.
        let dist: f64 = c
            .time_s
            .windows(2)
            .zip(c.speed_mps.windows(2))
            .map(|(t, v)| 0.5 * (v[0] + v[1]) * (t[1] - t[0]))
            .sum();
        assert!((dist - 3000.0).abs() < 1e-6, "{dist} m");
        let mut dwell = 0.0;
        for (t, v) in c.time_s.windows(2).zip(c.speed_mps.windows(2)) {
            let a = (v[1] - v[0]) / (t[1] - t[0]);
            assert!(
                a <= d.accel_mps2 + 1e-9 && a >= -d.decel_mps2 - 1e-9,
                "{a} m/s²"
            );
            if v[0] == 0.0 && v[1] == 0.0 {
                dwell += t[1] - t[0];
            }
        }
        assert!((dwell - 15.0).abs() < 1e-9, "{dwell} s standing");
        assert!(c.speed_mps.iter().all(|&v| v <= 20.0 + 1e-12));
        assert!(c.speed_mps.iter().any(|&v| (v - 20.0).abs() < 1e-12));
        assert_eq!(*c.speed_mps.last().unwrap(), 0.0);
        // Analytic: 0 → 20 m/s at 1 m/s² (20 s, 200 m), 20 → 0 (20 s, 200 m), 1600 m at
        // 20 m/s (80 s); 0 → 10 m/s (10 s, 50 m) and back (10 s, 50 m), 900 m at 10 m/s (90
        // s); dwell 15 s. Total 245 s.
        let total = c.time_s.last().unwrap();
        assert!((total - 245.0).abs() < 0.05, "{total} s");
    }

    /// A row the driver cannot read is refused by its number.
    #[test]
    fn bad_rows_are_named() {
        let d = DriverModel::default();
        for (rows, needle) in [
            (
                vec![row(0.0, 50.0, 0.0), row(0.0, 50.0, 0.0)],
                "row 1: distance",
            ),
            (
                vec![row(0.0, 50.0, 3.0), row(100.0, 50.0, 0.0)],
                "row 0: a stop time",
            ),
            (
                vec![
                    row(0.0, 50.0, 0.0),
                    row(50.0, 0.0, 0.0),
                    row(100.0, 50.0, 0.0),
                ],
                "row 1: a target speed of 0",
            ),
            (
                vec![row(0.0, -5.0, 0.0), row(100.0, 50.0, 0.0)],
                "row 0: target speed",
            ),
        ] {
            let e = drive_distance_cycle("t", &rows, d).unwrap_err().to_string();
            assert!(e.contains(needle), "{e}");
        }
        let slow = DriverModel {
            accel_mps2: 0.0,
            ..d
        };
        let e = drive_distance_cycle("t", &[row(0.0, 50.0, 0.0), row(100.0, 50.0, 0.0)], slow)
            .unwrap_err()
            .to_string();
        assert!(e.contains("acceleration 0"), "{e}");
    }
}
