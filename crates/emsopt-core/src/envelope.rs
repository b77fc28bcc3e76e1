//! ΔSOC of a PMP pass as a function of the equivalence factor, frozen at one pass's
//! trajectory: what lets OPTI1 find its co-state without re-simulating the cycle per trial.
//!
//! At step `k` the search picks, among its candidates `j`, the one minimising
//! `H_j(c) = P_j + c·x_j` (W), with `P_j = Q_lhv·ṁ_j` (W), `x_j` the stored current (A,
//! [`crate::flows::BusFlows::i_stored`]) and `c = −λ1/Q_bat = s1·U_oc(SOC0)` (V). As `c`
//! grows the winner walks along the lower convex hull of the points `(x_j, P_j)` towards
//! smaller `x` (more charge), so the step's SOC change `−x·Δt/Q` is a step function of `c`
//! that jumps at the hull's edges. Summed over the pass, `ΔSOC(c)` is a base plus one jump
//! per edge: sorted once, its root is read off without another pass. The candidates' points
//! depend on the SOC and on the previous current only through `U_oc`, `R`, the charge
//! acceptance and the rate limit, so the root at one pass's trajectory is close to the
//! true one; [`crate::case1::opti`] checks it with exact passes.

/// The jumps of `ΔSOC(c)` over one pass, within a window of `c`.
#[derive(Clone, Debug)]
pub struct Envelope {
    /// `(c, ΔSOC added for every c above it)`, one per hull edge of every step.
    jumps: Vec<(f64, f64)>,
    /// ΔSOC at the window's start: every step at its winner there.
    base: f64,
    /// Where the jumps are kept, V (either end may be infinite).
    window: [f64; 2],
    /// One step's hull: `(x_j, P_j)`; the jumps above the root search's start.
    hull: Vec<(f64, f64)>,
    /// One step's candidates when they come out of order; the jumps below the root
    /// search's start.
    sorted: Vec<(f64, f64)>,
}

impl Default for Envelope {
    /// Empty, over every `c`.
    fn default() -> Self {
        Envelope::with_capacity(0)
    }
}

impl Envelope {
    /// An empty envelope over every `c`, with room for `jumps` edges.
    pub fn with_capacity(jumps: usize) -> Self {
        Envelope {
            jumps: Vec::with_capacity(jumps),
            base: 0.0,
            window: [f64::NEG_INFINITY, f64::INFINITY],
            hull: Vec::new(),
            sorted: Vec::new(),
        }
    }

    /// Forgets every step (keeps the memory) and keeps, from now on, the jumps in `window`
    /// (V, either end may be infinite; ordered).
    pub fn start(&mut self, window: [f64; 2]) {
        self.jumps.clear();
        self.base = 0.0;
        self.window = window;
    }

    /// Number of jumps (hull edges) recorded.
    pub fn len(&self) -> usize {
        self.jumps.len()
    }

    /// True before any edge.
    pub fn is_empty(&self) -> bool {
        self.jumps.is_empty()
    }

    /// Adds one step: `candidates` as `(x_j, P_j)` (A, W) in the search's index order (ties
    /// of `H` keep the lower index), a non-finite `P_j` for an inadmissible candidate, and
    /// `dt_over_q = Δt/Q_bat` (1/A). Only the hull between the winners at the window's
    /// ends ([`Envelope::start`]) is kept: [`Envelope::delta_soc`] is exact on the window.
    /// A step without an admissible candidate adds nothing.
    pub fn add_step(&mut self, candidates: &[(f64, f64)], dt_over_q: f64) {
        let window = self.window;
        // Index order has x decreasing (more alternator current, less discharge); if a
        // step's does not, its candidates are ordered by x first, the lower index first
        // among equal x, so that the same rule picks among them.
        let ordered = candidates.windows(2).all(|w| w[1].0 < w[0].0);
        let pts: &[(f64, f64)] = if ordered {
            candidates
        } else {
            self.sorted.clear();
            self.sorted.extend_from_slice(candidates);
            self.sorted.sort_by(|a, b| b.0.total_cmp(&a.0));
            &self.sorted
        };
        // The winners at the window's ends: the hull between them is the whole story there
        // (with x monotone in the order, points outside cannot shape it).
        let (Some(a), Some(b)) = (winner(pts, window[0]), winner(pts, window[1])) else {
            return;
        };
        let hull = &mut self.hull;
        hull.clear();
        for &(x, p) in &pts[a..=b.max(a)] {
            if !(p.is_finite() && x.is_finite()) {
                continue;
            }
            // Pop while the top wins nowhere: the new line undercuts it before it undercuts
            // the one below (cross-multiplied: both spans of x are positive).
            let mut keep = true;
            while let Some(&(xt, pt)) = hull.last() {
                if x >= xt {
                    // Same stored current: the later one only counts if it costs less.
                    if p < pt {
                        hull.pop();
                        continue;
                    }
                    keep = false;
                    break;
                }
                let Some(&(xu, pu)) = hull.len().checked_sub(2).map(|i| &hull[i]) else {
                    break;
                };
                if (pt - pu) * (xt - x) >= (p - pt) * (xu - xt) {
                    hull.pop();
                } else {
                    break;
                }
            }
            if keep {
                hull.push((x, p));
            }
        }
        let Some(&(x0, _)) = hull.first() else {
            return;
        };
        self.base -= x0 * dt_over_q;
        for w in hull.windows(2) {
            let c = (w[1].1 - w[0].1) / (w[0].0 - w[1].0);
            self.jumps.push((c, (w[0].0 - w[1].0) * dt_over_q));
        }
    }

    /// `ΔSOC(c)` frozen at the recorded steps, for `c` in the window: `base + Σ jumps below
    /// c` (a tie keeps the lower index, so a jump at exactly `c` is not counted).
    pub fn delta_soc(&self, c: f64) -> f64 {
        self.base
            + self
                .jumps
                .iter()
                .filter(|j| j.0 < c)
                .map(|j| j.1)
                .sum::<f64>()
    }

    /// The middle of the interval of `c` (V) where `|ΔSOC(c) − target| ≤ half_band`, or of
    /// the jump that crosses the band when none is inside it, with `ΔSOC` there; the
    /// window's end when the band lies beyond it; `None` when `ΔSOC` stays on one side of
    /// the band over every `c` of an unbounded window. Looks for the band's edges outwards
    /// from `c0` (in the window) by weighted selection, so the jumps are never sorted.
    /// `ΔSOC` at the result is summed from `c0` (within rounding of
    /// [`Envelope::delta_soc`]).
    pub fn root_near(&mut self, c0: f64, target: f64, half_band: f64) -> Option<(f64, f64)> {
        let (low, high) = (target - half_band, target + half_band);
        // One split of the jumps about c0; ΔSOC(c0) counts those below it.
        let (below, above) = (&mut self.sorted, &mut self.hull);
        below.clear();
        above.clear();
        for &j in &self.jumps {
            if j.0 < c0 {
                below.push(j);
            } else {
                above.push(j);
            }
        }
        let f0 = self.base + below.iter().map(|j| j.1).sum::<f64>();
        let [start, end] = self.window;
        let mut crossing = |level: f64, strict: bool| -> Option<f64> {
            let reached = |f: f64| if strict { f > level } else { f >= level };
            if reached(f0) {
                // Down from c0: ΔSOC at or below jump c_b no longer counts it; the first
                // jump (descending c) at which the jumps removed leave the level.
                let room = f0 - level;
                let c = first_reaching(
                    below,
                    |a, b| b.total_cmp(&a),
                    |sum| beyond(sum, room, !strict),
                );
                Some(c.unwrap_or(start))
            } else {
                // Up from c0: ΔSOC just above jump c_b counts it; the first jump (ascending
                // c) at which the jumps from c0 reach the level.
                let need = level - f0;
                let c = first_reaching(
                    above,
                    |a, b| a.total_cmp(&b),
                    |sum| beyond(sum, need, strict),
                );
                c.or(end.is_finite().then_some(end))
            }
        };
        let lo = crossing(low, false)?;
        let hi = crossing(high, true)?;
        let c = if lo == f64::NEG_INFINITY {
            // Already inside the band at c → −∞ (only a degenerate drive): below the first
            // jump that leaves it.
            if hi == f64::NEG_INFINITY {
                return None;
            }
            hi - hi.abs().max(1.0)
        } else if lo == hi && lo > start && lo < end {
            // One jump crosses the band: its side nearer the target (at the jump itself the
            // tie keeps the lower side; just above it, the upper).
            let jump: f64 = above
                .iter()
                .chain(below.iter())
                .filter(|j| j.0 == lo)
                .map(|j| j.1)
                .sum();
            let under = if lo >= c0 {
                f0 + above.iter().filter(|j| j.0 < lo).map(|j| j.1).sum::<f64>()
            } else {
                f0 - below.iter().filter(|j| j.0 >= lo).map(|j| j.1).sum::<f64>()
            };
            if (under + jump - target).abs() < (under - target).abs() {
                lo + 1e-9 * lo.abs().max(1e-300)
            } else {
                lo
            }
        } else {
            0.5 * (lo + hi)
        };
        let f = if c >= c0 {
            f0 + above.iter().filter(|j| j.0 < c).map(|j| j.1).sum::<f64>()
        } else {
            f0 - below.iter().filter(|j| j.0 >= c).map(|j| j.1).sum::<f64>()
        };
        Some((c, f))
    }
}

/// `sum > bound` when `strict`, else `sum ≥ bound`.
fn beyond(sum: f64, bound: f64, strict: bool) -> bool {
    if strict {
        sum > bound
    } else {
        sum >= bound
    }
}

/// The key of the first element, in `order` of keys, at which the running sum of the
/// values satisfies `enough` (monotone in the sum; the values are positive), or `None`:
/// quickselect on the keys, each level summing the half before its pivot, O(n) expected.
fn first_reaching(
    v: &mut [(f64, f64)],
    order: impl Fn(f64, f64) -> std::cmp::Ordering,
    enough: impl Fn(f64) -> bool,
) -> Option<f64> {
    let (mut lo, mut hi) = (0, v.len());
    let mut sum = 0.0;
    while hi - lo > 16 {
        let mid = lo + (hi - lo) / 2;
        v[lo..hi].select_nth_unstable_by(mid - lo, |a, b| order(a.0, b.0));
        let before: f64 = v[lo..mid].iter().map(|j| j.1).sum();
        if enough(sum + before) {
            hi = mid;
        } else {
            sum += before;
            if enough(sum + v[mid].1) {
                return Some(v[mid].0);
            }
            sum += v[mid].1;
            lo = mid + 1;
        }
    }
    let rest = &mut v[lo..hi];
    rest.sort_unstable_by(|a, b| order(a.0, b.0));
    for &(c, d) in rest.iter() {
        sum += d;
        if enough(sum) {
            return Some(c);
        }
    }
    None
}

/// The index of the lowest `P_j + c·x_j` (the lowest index among ties); at `c = ∓∞` the
/// first and the last admissible candidate.
fn winner(pts: &[(f64, f64)], c: f64) -> Option<usize> {
    let ok = |&(x, p): &(f64, f64)| p.is_finite() && x.is_finite();
    if c == f64::NEG_INFINITY {
        return pts.iter().position(ok);
    }
    if c == f64::INFINITY {
        return pts.iter().rposition(ok);
    }
    let mut best = (usize::MAX, f64::INFINITY);
    for (j, pt) in pts.iter().enumerate() {
        let v = pt.1 + c * pt.0;
        if ok(pt) && v < best.1 {
            best = (j, v);
        }
    }
    (best.0 != usize::MAX).then_some(best.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The lowest-index argmin of `P_j + c·x_j`, as the search picks.
    fn argmin(cands: &[(f64, f64)], c: f64) -> Option<usize> {
        let mut best: Option<(usize, f64)> = None;
        for (j, &(x, p)) in cands.iter().enumerate() {
            let v = p + c * x;
            if v.is_finite() && best.is_none_or(|b| v < b.1) {
                best = Some((j, v));
            }
        }
        best.map(|b| b.0)
    }

    fn brute(steps: &[Vec<(f64, f64)>], dt_q: f64, c: f64) -> f64 {
        steps
            .iter()
            .filter_map(|s| argmin(s, c).map(|j| -s[j].0 * dt_q))
            .sum()
    }

    fn candidates() -> impl Strategy<Value = Vec<(f64, f64)>> {
        // x decreasing with the index (as the search gives), P anywhere, some inadmissible.
        prop::collection::vec((0.1f64..5.0, 0.0f64..3000.0, 0u8..10), 1..40).prop_map(|v| {
            let mut x = 60.0;
            v.into_iter()
                .map(|(dx, p, bad)| {
                    x -= dx;
                    (x, if bad == 0 { f64::INFINITY } else { p })
                })
                .collect()
        })
    }

    proptest! {
        /// The envelope's ΔSOC(c) is the brute-force sum of every step's argmin, at c in its
        /// window away from the jumps (where the two agree on the tie rule too).
        #[test]
        fn frozen_delta_soc_is_the_sum_of_the_argmins(
            steps in prop::collection::vec(candidates(), 1..12),
            probes in prop::collection::vec(-400.0f64..400.0, 20),
            window in (-500.0f64..300.0, 0.0f64..600.0, 0u8..4),
        ) {
            let (a, w, open) = window;
            let window = match open {
                0 => [f64::NEG_INFINITY, f64::INFINITY],
                1 => [f64::NEG_INFINITY, a + w],
                2 => [a, f64::INFINITY],
                _ => [a, a + w],
            };
            let dt_q = 1.0 / 3600.0;
            let mut env = Envelope::default();
            env.start(window);
            for s in &steps {
                env.add_step(s, dt_q);
            }
            for c in probes {
                let near = env.jumps.iter().any(|j| (j.0 - c).abs() < 1e-6)
                    || (c - window[0]).abs() < 1e-6;
                if !near && c >= window[0] && c <= window[1] {
                    let (a, b) = (env.delta_soc(c), brute(&steps, dt_q, c));
                    prop_assert!((a - b).abs() < 1e-12, "c {c}: {a} vs {b}");
                }
            }
        }

        /// Out of index order the same rule holds: equal x keep the lower index.
        #[test]
        fn unordered_candidates_give_the_same_envelope(
            mut s in candidates(), c in -400.0f64..400.0, swap in 0usize..40,
        ) {
            let n = s.len();
            s.swap(swap % n, (swap / 2) % n);
            let mut env = Envelope::default();
            env.start([f64::NEG_INFINITY, f64::INFINITY]);
            env.add_step(&s, 1.0);
            let near = env.jumps.iter().any(|j| (j.0 - c).abs() < 1e-6);
            if !near {
                prop_assert!((env.delta_soc(c) - brute(&[s], 1.0, c)).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn root_is_the_middle_of_the_band() {
        // Two candidates per step: x = 10 A at 0 W, x = −9 A at 190 + k W, which wins from
        // c = (190 + k)/19 = 10 + k/19 V. Ten steps of Δt/Q = 1/1000: ΔSOC goes from −0.1
        // by 0.019 at each jump.
        let mut env = Envelope::default();
        env.start([f64::NEG_INFINITY, f64::INFINITY]);
        for k in 0..10 {
            env.add_step(&[(10.0, 0.0), (-9.0, 190.0 + k as f64)], 1e-3);
        }
        assert!((env.delta_soc(0.0) + 0.1).abs() < 1e-15);
        assert!((env.delta_soc(100.0) - 0.09).abs() < 1e-15);
        // |ΔSOC| ≤ 0.015 past the 5th jump (−0.005) and the 6th (+0.014), until the 7th.
        // From any anchor, with any first window.
        for c0 in [0.0, 10.1, 10.3, 50.0, 10.25] {
            let root = |env: &mut Envelope, target, band| {
                let (c, f) = env.root_near(c0, target, band).unwrap();
                assert!((f - env.delta_soc(c)).abs() < 1e-15);
                c
            };
            let r = root(&mut env, 0.0, 0.015);
            assert!((r - (10.0 + 5.0 / 19.0)).abs() < 1e-12, "{c0}: {r}");
            assert!(env.delta_soc(r).abs() <= 0.015);
            // A band narrower than one jump: the jump that crosses it (the 6th).
            let r = root(&mut env, 0.0, 0.001);
            assert!((r - (10.0 + 5.0 / 19.0)).abs() < 1e-12, "{c0}: {r}");
            // Its upper side when that is nearer the target.
            let r = root(&mut env, 0.01, 0.001);
            let sixth = 10.0 + 5.0 / 19.0;
            assert!(r > sixth && r - sixth < 1e-7, "{c0}: {r}");
            assert!((env.delta_soc(r) - 0.014).abs() < 1e-12);
            let r = root(&mut env, 0.0, 0.0055);
            assert!((r - (10.0 + 4.5 / 19.0)).abs() < 1e-12, "{c0}: {r}");
            // Aiming off zero: ΔSOC = +0.033 after the 7th jump, 0.052 after the 8th, which
            // crosses the band 0.035..0.045; 0.033 is inside 0.03..0.04 from the 7th to the 8th.
            let r = root(&mut env, 0.04, 0.005);
            assert!((r - (10.0 + 7.0 / 19.0)).abs() < 1e-12, "{c0}: {r}");
            let r = root(&mut env, 0.035, 0.005);
            assert!((r - (10.0 + 6.5 / 19.0)).abs() < 1e-12, "{c0}: {r}");
            // Out of reach on either side.
            assert_eq!(env.root_near(c0, 0.2, 1e-3), None);
            assert_eq!(env.root_near(c0, -0.2, 1e-3), None);
        }
        // Within a window: the window's end when the band lies beyond it.
        let mut win = Envelope::default();
        win.start([10.1, 10.3]);
        for k in 0..10 {
            win.add_step(&[(10.0, 0.0), (-9.0, 190.0 + k as f64)], 1e-3);
        }
        assert_eq!(win.len(), 4);
        assert_eq!(
            win.root_near(10.2, 0.0, 0.001).unwrap().0,
            10.0 + 5.0 / 19.0
        );
        // The band 0 ± 0.015 starts at the 5th jump and ends past the window.
        let (c, f) = win.root_near(10.2, 0.0, 0.015).unwrap();
        assert_eq!(c, 0.5 * (10.0 + 4.0 / 19.0 + 10.3));
        assert!((f - win.delta_soc(c)).abs() < 1e-15);
        assert!((f - env.delta_soc(c)).abs() < 1e-15);
        assert_eq!(win.root_near(10.2, 0.08, 0.001).unwrap().0, 10.3);
        assert_eq!(win.root_near(10.2, -0.08, 0.001).unwrap().0, 10.1);
        // Never reaching zero: no root.
        let mut env = Envelope::default();
        env.start([f64::NEG_INFINITY, f64::INFINITY]);
        env.add_step(&[(10.0, 0.0), (5.0, 10.0)], 1e-3);
        assert_eq!(env.root_near(1.0, 0.0, 1e-4), None);
    }
}
