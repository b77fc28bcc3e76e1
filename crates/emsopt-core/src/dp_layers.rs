//! The cost-to-go layers `J_0 … J_N` of a backward DP. They are kept whole when they fit in
//! a byte budget; otherwise only every `stride`-th layer (`stride ≈ √(N+1)`) is kept as a
//! checkpoint, and the forward pass recomputes the layers between two checkpoints, one
//! segment at a time, from the upper one. The recomputation is the same function on the same
//! inputs, so it gives the same bits; memory grows with `√N` instead of `N`, for the time of
//! one more backward pass.

use crate::kernel::CHUNK;
use emsopt_controller::minimiser::Linspace;
use emsopt_controller::table::LastSegment;
use rayon::prelude::*;

/// Cost-to-go bytes kept whole by default; a longer trip (or a finer grid) is checkpointed.
/// DP1 on its default grid (1001 SOC nodes) stays whole up to 8 000 steps (2.2 h at 1 s).
pub const WHOLE_TABLE_BYTES: usize = 64 << 20;

/// One backward DP: its layer size, its length and the recursion.
pub(crate) trait Backward: Sync {
    /// States per layer.
    fn per(&self) -> usize;
    /// Steps `N`: layers `0..=N`.
    fn steps(&self) -> usize;
    /// `J_N` into `out`.
    fn terminal(&self, out: &mut [f64]);
    /// `J_k` from `J_{k+1}` (`next`) into `out`; each state independently (the result does
    /// not depend on the number of threads).
    fn step(&self, k: usize, next: &[f64], out: &mut [f64]);
}

/// Sweeps `out`'s states in parallel with `f(state index) -> cost`.
pub(crate) fn sweep(out: &mut [f64], f: impl Fn(usize) -> f64 + Sync) {
    out.par_iter_mut().enumerate().for_each(|(i, c)| *c = f(i));
}

/// [`sweep`] with scratch: `f(scratch, state index) -> cost`, a scratch from `init` per
/// piece of work rayon splits the states into (not per state). Each state's cost must not
/// depend on what earlier states left in it.
pub(crate) fn sweep_with<S>(
    out: &mut [f64],
    init: impl Fn() -> S + Sync + Send,
    f: impl Fn(&mut S, usize) -> f64 + Sync,
) {
    out.par_iter_mut()
        .enumerate()
        .for_each_init(init, |s, (i, c)| *c = f(s, i));
}

/// The kept layers of a solved DP.
#[derive(Clone, Debug, PartialEq)]
pub struct Layers {
    per: usize,
    steps: usize,
    /// 1: every layer kept.
    stride: usize,
    /// Layers `0, stride, 2·stride, …` and `N`.
    kept: Vec<f64>,
}

impl Layers {
    /// Runs the backward pass of `b`, keeping every layer when `(N+1)·per·8 ≤ budget_bytes`,
    /// else checkpoints; tells `progress` of every step and stops when it asks.
    pub(crate) fn solve(
        b: &impl Backward,
        budget_bytes: usize,
        what: &str,
        progress: &dyn crate::progress::Progress,
    ) -> crate::Result<Layers> {
        let (per, steps) = (b.per(), b.steps());
        let whole = (steps + 1).checked_mul(per).and_then(|n| n.checked_mul(8));
        let stride = if whole.is_some_and(|w| w <= budget_bytes) {
            1
        } else {
            ((steps + 1) as f64).sqrt().ceil() as usize
        };
        let slots = steps / stride + 1 + usize::from(!steps.is_multiple_of(stride));
        let mut layers = Layers {
            per,
            steps,
            stride,
            kept: vec![0.0; slots * per],
        };
        let (mut next, mut cur) = (vec![0.0; per], vec![0.0; per]);
        b.terminal(&mut next);
        layers.keep(steps, &next);
        progress.start(what, steps as u64);
        for k in (0..steps).rev() {
            b.step(k, &next, &mut cur);
            layers.keep(k, &cur);
            std::mem::swap(&mut next, &mut cur);
            progress.advance(1);
            if progress.cancelled() {
                progress.finish();
                return Err(crate::Error::Cancelled);
            }
        }
        progress.finish();
        Ok(layers)
    }

    fn slot(&self, k: usize) -> Option<usize> {
        if k.is_multiple_of(self.stride) {
            Some(k / self.stride)
        } else if k == self.steps {
            Some(self.kept.len() / self.per - 1)
        } else {
            None
        }
    }

    fn keep(&mut self, k: usize, layer: &[f64]) {
        if let Some(s) = self.slot(k) {
            self.kept[s * self.per..(s + 1) * self.per].copy_from_slice(layer);
        }
    }

    /// Layer `k` if it is kept (always for `k = 0` and `k = N`).
    pub fn kept(&self, k: usize) -> Option<&[f64]> {
        self.slot(k)
            .map(|s| &self.kept[s * self.per..(s + 1) * self.per])
    }

    /// Whether only checkpoints are kept.
    pub fn checkpointed(&self) -> bool {
        self.stride > 1
    }

    /// Bytes of cost-to-go a solve and its forward pass hold at most: the kept layers and
    /// one segment.
    pub fn bytes(&self) -> usize {
        (self.kept.len() + (self.stride - 1) * self.per) * std::mem::size_of::<f64>()
    }
}

/// The forward pass's window on the layers: a kept layer, or the segment it recomputed.
#[derive(Clone, Debug, Default)]
pub(crate) struct Segment {
    base: Option<usize>,
    buf: Vec<f64>,
}

impl Segment {
    /// Layer `m` of `layers` (solved by `b`), recomputing its segment when it is not kept.
    pub(crate) fn layer<'s>(
        &'s mut self,
        layers: &'s Layers,
        b: &impl Backward,
        m: usize,
    ) -> &'s [f64] {
        if let Some(l) = layers.kept(m) {
            return l;
        }
        let (per, stride) = (layers.per, layers.stride);
        let base = m / stride * stride;
        if self.base != Some(base) {
            let top = (base + stride).min(layers.steps);
            let upper = layers.kept(top).unwrap_or(&[]);
            self.buf.resize((stride - 1) * per, 0.0);
            for l in (base + 1..top).rev() {
                let i = l - base - 1;
                let (head, tail) = self.buf.split_at_mut((i + 1) * per);
                let next = if l + 1 == top { upper } else { &tail[..per] };
                b.step(l, next, &mut head[i * per..]);
            }
            self.base = Some(base);
        }
        let i = m - base - 1;
        &self.buf[i * per..(i + 1) * per]
    }
}

/// Cost of an infeasible control or state, kg: far above any cycle's fuel, finite.
pub const INFEASIBLE_KG: f64 = 1.0e3;

/// `v` a finite number above 0, or the parameter error naming `name`.
pub(crate) fn positive(name: &str, v: f64) -> crate::Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(crate::Error::Parameter {
            name: name.into(),
            value: v,
            problem: "must be a positive number".into(),
        })
    }
}

/// `J(x)` interpolated on the grid (`j` holds one value per node); outside it, the edge
/// value plus the infeasible cost. The indices are held to `j`'s length, so the optimiser
/// drops the bounds checks (and the loops over candidates have no exit).
#[inline(always)]
pub(crate) fn interp(grid: &Linspace, j: &[f64], x: f64) -> f64 {
    let n = j.len();
    debug_assert_eq!(n, grid.len());
    if n < 2 {
        return f64::NAN;
    }
    let f = (x - grid.lo) / grid.spacing();
    let edge = if f < 0.0 { j[0] } else { j[n - 1] };
    let i = ((f as i64).max(0) as usize).min(n - 2);
    let t = f - i as f64;
    let v = j[i] + t * (j[i + 1] - j[i]);
    if f >= -1e-9 && f <= (n - 1) as f64 + 1e-9 {
        v
    } else {
        INFEASIBLE_KG + edge
    }
}

/// [`interp`] in place: each `xs[k]` replaced by `J(xs[k])`, the same bits, in passes a
/// block of [`CHUNK`] at a time: locate every point (vector lanes, the division included),
/// read the two values of each (the one scalar pass), interpolate and apply the edge rule
/// (vector lanes). The index is held to the grid's last segment before the conversion, as
/// [`interp`]'s saturating cast and clamp give.
#[inline(always)]
pub(crate) fn interp_each(grid: &Linspace, j: &[f64], xs: &mut [f64]) {
    let n = j.len();
    debug_assert_eq!(n, grid.len());
    if n < 2 {
        xs.fill(f64::NAN);
        return;
    }
    let (lo, h, last, top) = (grid.lo, grid.spacing(), LastSegment::of(n), (n - 1) as f64);
    let (first_j, last_j) = (j[0], j[n - 1]);
    let (mut seg, mut t, mut f) = ([0i32; CHUNK], [0.0; CHUNK], [0.0; CHUNK]);
    let (mut a, mut b) = ([0.0; CHUNK], [0.0; CHUNK]);
    for xs in xs.chunks_mut(CHUNK) {
        let m = xs.len();
        for k in 0..m {
            let fk = (xs[k] - lo) / h;
            let i = last.floor(fk);
            (seg[k], t[k], f[k]) = (i, fk - f64::from(i), fk);
        }
        for k in 0..m {
            let i = seg[k] as usize;
            (a[k], b[k]) = (j[i.min(n - 2)], j[i.min(n - 2) + 1]);
        }
        for k in 0..m {
            let v = a[k] + t[k] * (b[k] - a[k]);
            let edge = if f[k] < 0.0 { first_j } else { last_j };
            xs[k] = if f[k] >= -1e-9 && f[k] <= top + 1e-9 {
                v
            } else {
                INFEASIBLE_KG + edge
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use emsopt_controller::minimiser::Linspace;

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(1000))]
        /// A chunk of cost-to-go look-ups at once gives each look-up's bits: inside the
        /// grid, at its nodes and ends, within the 1e-9 tolerance outside them, beyond them
        /// (the edge value plus the infeasible cost), NaN, over lengths that cross a chunk.
        #[test]
        fn interp_each_is_interp_for_each_point(
            xs in proptest::collection::vec(
                proptest::prop_oneof![
                    0.55f64..0.85,
                    proptest::strategy::Just(0.6),
                    proptest::strategy::Just(0.8),
                    proptest::strategy::Just(0.6 - 1e-12),
                    proptest::strategy::Just(0.8 + 1e-12),
                    proptest::strategy::Just(f64::NAN),
                    proptest::strategy::Just(f64::NEG_INFINITY),
                ],
                0..80,
            ),
            points in 2usize..9,
        ) {
            let grid = Linspace::new(0.6, 0.8, points);
            let j: Vec<f64> = (0..grid.len()).map(|i| 0.3 + (i as f64 * 0.7).sin()).collect();
            let mut each = xs.clone();
            interp_each(&grid, &j, &mut each);
            for (&x, &v) in xs.iter().zip(&each) {
                proptest::prop_assert_eq!(v.to_bits(), interp(&grid, &j, x).to_bits(), "x = {}", x);
            }
        }
    }
}
