//! The pieces of the step-wise searches: the candidate grid ([`Linspace`]), the best node
//! ([`Best`]), the golden-section refinement around it ([`refine_1d`]), and the search
//! grids' settings. The searches themselves are in [`crate::case1::search`] and [`crate::case2::search`]. Allocates nothing.

#[cfg(feature = "serde")]
use serde::{Deserialize, Serialize};

#[doc(hidden)]
/// The lane width of every chunked kernel: the points a pass handles at once, whose
/// scratch lives on the stack ([`first_min_of`], the searches' `scan`, the tables'
/// `EvenCut::at_each`, the steps' chunked evaluation, DP's cost-to-go look-ups). One
/// width, so that the kernels' blocks line up.
pub const CHUNK: usize = 32;

/// `n ≥ 2` evenly spaced points from `lo` to `hi`, both included (one point if equal).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Linspace {
    /// First point.
    pub lo: f64,
    /// Last point.
    pub hi: f64,
    /// Number of points.
    pub n: usize,
    step: f64,
}

impl Linspace {
    /// The grid; collapses to one point when `hi ≤ lo`.
    pub fn new(lo: f64, hi: f64, n: usize) -> Self {
        let n = if hi > lo { n.max(2) } else { 1 };
        let hi = hi.max(lo);
        Linspace {
            lo,
            hi,
            n,
            step: if n > 1 {
                (hi - lo) / (n - 1) as f64
            } else {
                0.0
            },
        }
    }

    /// Spacing between points (0 for one point).
    pub fn spacing(&self) -> f64 {
        self.step
    }

    /// Fills `out` with points `start, start + 1, …`: exactly [`Linspace::get`]'s values,
    /// the index counted in floats (exact below 2^53) instead of converted from an integer
    /// for each point, which costs several instructions on x86-64.
    #[inline(always)]
    pub fn fill(&self, start: usize, out: &mut [f64]) {
        let mut j = start as f64;
        for o in out.iter_mut() {
            *o = self.lo + j * self.step;
            j += 1.0;
        }
        if start + out.len() == self.n {
            if let Some(last) = out.last_mut() {
                *last = self.hi;
            }
        }
    }
}

impl Linspace {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Never: a grid has at least one point.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Point `i` (the last is `hi` exactly).
    #[inline]
    pub fn get(&self, i: usize) -> f64 {
        if i + 1 == self.n {
            self.hi
        } else {
            self.lo + i as f64 * self.step
        }
    }
}

/// The best candidate found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Best<C> {
    /// The control.
    pub control: C,
    /// Its cost (the Hamiltonian), W.
    pub value: f64,
    /// Its index in the set.
    pub index: usize,
}

/// The index and value of the lowest of `v`, the first of equal lowest values; a NaN or
/// +∞ never wins, so `(usize::MAX, +∞)` when no value is below +∞. The same answer as the
/// plain loop `if v[k] < best { best = v[k]; j = k }`, computed in four lanes that each keep
/// their own running minimum (over `k ≡ lane mod 4`) and are merged at the end: the plain
/// loop is one chain of dependent comparisons, four cycles a candidate; the lanes are
/// independent, and the merge takes the lowest value, the lowest index among equals.
#[inline(always)]
pub fn first_min(v: &[f64]) -> (usize, f64) {
    const L: usize = 4;
    let mut lv = [f64::INFINITY; L];
    let mut lj = [usize::MAX; L];
    let mut take = |l: usize, k: usize, x: f64| {
        let better = x < lv[l];
        lv[l] = if better { x } else { lv[l] };
        lj[l] = if better { k } else { lj[l] };
    };
    let quads = v.chunks_exact(L);
    let rest = quads.remainder();
    for (c, w) in quads.enumerate() {
        for (l, &x) in w.iter().enumerate() {
            take(l, c * L + l, x);
        }
    }
    let base = v.len() - rest.len();
    for (l, &x) in rest.iter().enumerate() {
        take(l, base + l, x);
    }
    let (mut best_v, mut best_j) = (lv[0], lj[0]);
    for l in 1..L {
        if lv[l] < best_v || (lv[l] == best_v && lj[l] < best_j) {
            (best_v, best_j) = (lv[l], lj[l]);
        }
    }
    (best_j, best_v)
}

/// [`first_min`] over `n` values that `fill(start, out)` writes, `out[k]` being value
/// `start + k`, a block of at most [`CHUNK`] at a time into a buffer on the stack (so that a long
/// axis costs no large scratch to clear): the same index and value as [`first_min`] over
/// all `n` at once.
#[inline(always)]
pub fn first_min_of(n: usize, mut fill: impl FnMut(usize, &mut [f64])) -> (usize, f64) {
    const BLOCK: usize = CHUNK;
    let mut buf = [0.0; BLOCK];
    let (mut best_j, mut best_v) = (usize::MAX, f64::INFINITY);
    let mut start = 0;
    while start < n {
        let m = (n - start).min(BLOCK);
        fill(start, &mut buf[..m]);
        let (k, v) = first_min(&buf[..m]);
        // Strictly lower only: an earlier block keeps its ties.
        if v < best_v {
            (best_j, best_v) = (start + k, v);
        }
        start += m;
    }
    (best_j, best_v)
}

/// Golden-section refinement of a 1-D minimum in `[lo, hi]` starting from `best`;
/// returns the better of `best` and the refined point.
pub fn refine_1d(
    best: Best<f64>,
    lo: f64,
    hi: f64,
    iterations: usize,
    mut cost: impl FnMut(f64) -> Option<f64>,
) -> Best<f64> {
    const G: f64 = 0.618_033_988_749_894_9;
    let (mut a, mut b) = (lo, hi);
    let big = f64::MAX;
    let mut c = b - G * (b - a);
    let mut d = a + G * (b - a);
    let mut fc = cost(c).unwrap_or(big);
    let mut fd = cost(d).unwrap_or(big);
    for _ in 0..iterations {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - G * (b - a);
            fc = cost(c).unwrap_or(big);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + G * (b - a);
            fd = cost(d).unwrap_or(big);
        }
    }
    let (x, f) = if fc < fd { (c, fc) } else { (d, fd) };
    if f < best.value {
        Best {
            control: x,
            value: f,
            index: best.index,
        }
    } else {
        best
    }
}

/// Grid settings of the step-wise search.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct SearchGrid {
    /// Candidate alternator currents per step, both bounds included (≥ 2).
    pub points: usize,
    /// Golden-section iterations around the best node (0: off).
    pub refine_iterations: usize,
}

impl Default for SearchGrid {
    fn default() -> Self {
        SearchGrid {
            points: 101,
            refine_iterations: 0,
        }
    }
}

/// Grid of the 2-D search. The default 31 × 16 (5 A × 4 A steps on the default components)
/// gives RT2's fuel within 0.01 % of a 61 × 31 grid on the default scenario.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct DualSearchGrid {
    /// Alternator currents per step, both bounds included (2..=256).
    pub alt_points: usize,
    /// DC/DC output currents per step, both bounds included (2..=256).
    pub dc_points: usize,
}

impl Default for DualSearchGrid {
    fn default() -> Self {
        DualSearchGrid {
            alt_points: 31,
            dc_points: 16,
        }
    }
}

/// Largest number of points per axis of the 2-D search (its per-step tables live on the
/// stack).
pub const MAX_AXIS_POINTS: usize = 256;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fill_gives_the_points_of_get() {
        for (lo, hi, n) in [
            (0.0, 123.4, 101),
            (3.0, 3.0, 7),
            (-2.5, 7.1, 2),
            (0.1, 0.7, 33),
        ] {
            let set = Linspace::new(lo, hi, n);
            for start in [0, 1, set.n / 2, set.n - 1] {
                let mut out = [f64::NAN; 40];
                let m = (set.n - start).min(40);
                set.fill(start, &mut out[..m]);
                for (k, &v) in out[..m].iter().enumerate() {
                    assert_eq!(
                        v.to_bits(),
                        set.get(start + k).to_bits(),
                        "{lo} {hi} {n} {start} {k}"
                    );
                }
            }
        }
    }

    /// The plain loop [`first_min`] must agree with.
    fn first_min_plain(v: &[f64]) -> (usize, f64) {
        let (mut best_v, mut best_j) = (f64::INFINITY, usize::MAX);
        for (k, &x) in v.iter().enumerate() {
            if x < best_v {
                (best_v, best_j) = (x, k);
            }
        }
        (best_j, best_v)
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(2000))]
        /// The four lanes give the plain loop's index and value bits, over lengths that
        /// fill the lanes unevenly and values drawn from a handful (so ties across lanes are
        /// common), with NaN, ±∞ and both zeros among them.
        #[test]
        fn first_min_is_the_plain_loops(
            picks in proptest::collection::vec(0usize..9, 0..40),
        ) {
            let pool = [
                1.0, -1.0, 2.5, 0.0, -0.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1.0,
            ];
            let mut buf = [0.0; 40];
            for (b, &i) in buf.iter_mut().zip(&picks) {
                *b = pool[i];
            }
            let v = &buf[..picks.len()];
            let (j, x) = first_min(v);
            let (pj, px) = first_min_plain(v);
            proptest::prop_assert_eq!(j, pj, "{:?}", v);
            proptest::prop_assert_eq!(x.to_bits(), px.to_bits(), "{:?}", v);
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(500))]
        /// In blocks, over lengths up to three blocks and a half, the answer of all at once.
        #[test]
        fn first_min_of_is_first_min(picks in proptest::collection::vec(0usize..6, 0..112)) {
            let pool = [1.0, -1.0, 2.5, f64::NAN, f64::INFINITY, -1.0];
            let mut buf = [0.0; 112];
            for (b, &i) in buf.iter_mut().zip(&picks) {
                *b = pool[i];
            }
            let v = &buf[..picks.len()];
            let blocks = first_min_of(v.len(), |start, out| {
                out.copy_from_slice(&v[start..start + out.len()])
            });
            let (j, x) = first_min_plain(v);
            proptest::prop_assert_eq!(blocks.0, j);
            proptest::prop_assert_eq!(blocks.1.to_bits(), x.to_bits());
        }
    }

    #[test]
    fn first_min_has_no_winner_among_nans_and_infinities() {
        assert_eq!(first_min(&[]), (usize::MAX, f64::INFINITY));
        let (j, x) = first_min(&[f64::NAN, f64::INFINITY, f64::NAN, f64::NAN, f64::INFINITY]);
        assert_eq!((j, x), (usize::MAX, f64::INFINITY));
        assert_eq!(first_min(&[3.0, 2.0, 2.0, 5.0, 2.0, 1.0, 1.0]).0, 5);
    }

    #[test]
    fn grid_includes_both_bounds() {
        let g = Linspace::new(0.0, 10.0, 11);
        assert_eq!(g.get(0), 0.0);
        assert_eq!(g.get(10), 10.0);
        assert_eq!(Linspace::new(3.0, 3.0, 50).len(), 1);
    }

    #[test]
    fn refinement_finds_the_vertex() {
        let f = |x: f64| Some((x - 0.3).powi(2));
        // The best node of the grid 0, 0.5, 1.
        let b = Best {
            control: 0.5,
            value: 0.04,
            index: 1,
        };
        let r = refine_1d(b, 0.0, 1.0, 60, f);
        assert!((r.control - 0.3).abs() < 1e-6);
    }
}
