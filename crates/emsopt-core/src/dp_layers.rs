//! The cost-to-go layers `J_0 … J_N` of a backward DP. They are kept whole when they fit in
//! a byte budget; otherwise only every `stride`-th layer (`stride ≈ √(N+1)`) is kept as a
//! checkpoint, and the forward pass recomputes the layers between two checkpoints, one
//! segment at a time, from the upper one. The recomputation is the same function on the same
//! inputs, so it gives the same bits; memory grows with `√N` instead of `N`, for the time of
//! one more backward pass.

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
