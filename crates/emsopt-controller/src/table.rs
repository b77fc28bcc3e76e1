//! Table interpolation on borrowed data: the kernel every emsopt table runs (core's owned
//! tables delegate here), usable on an ECU with maps in flash.

/// An evenly spaced axis's location figures: `x_i = x0 + i·dx`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Uniform {
    x0: f64,
    inv_dx: f64,
    /// Index of the last segment, `n − 2`.
    last: LastSegment,
}

impl Uniform {
    /// The figures of `n` ≥ 2 nodes from `x0` spaced `dx` apart.
    pub fn new(x0: f64, dx: f64, n: usize) -> Self {
        Uniform {
            x0,
            inv_dx: 1.0 / dx,
            last: LastSegment::of(n),
        }
    }

    /// Segment index and fraction of `x` (see [`AxisRef::locate`]); no division.
    #[inline(always)]
    fn locate(&self, x: f64) -> (usize, f64) {
        let f = (x - self.x0) * self.inv_dx;
        let (i, i_f) = segment_index(f, self.last);
        (i, f - i_f)
    }
}

/// A strictly increasing axis over borrowed nodes (validated by whoever built it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisRef<'a> {
    /// The nodes, at least two, strictly increasing.
    pub nodes: &'a [f64],
    /// The location figures when the nodes are evenly spaced: O(1) location.
    pub uniform: Option<Uniform>,
}

/// `x` held to `[lo, hi]` (`lo ≤ hi`), NaN kept: `f64::clamp` without its check of the
/// bounds' order.
#[inline(always)]
fn hold(x: f64, lo: f64, hi: f64) -> f64 {
    let x = if x < lo { lo } else { x };
    if x > hi {
        hi
    } else {
        x
    }
}

/// `w_i + t·(w_{i+1} − w_i)`.
#[inline(always)]
fn lerp(values: &[f64], i: usize, t: f64) -> f64 {
    let w = &values[i..i + 2];
    w[0] + t * (w[1] - w[0])
}

/// `f` held to `[0, last]` (`last` not NaN), a NaN `f` to 0: `f.max(0.0).min(last)`'s
/// value (but for the sign of a zero, which no index sees), in one instruction each way on
/// x86-64 (`maxpd`, `minpd`: their operand order is this select's).
#[inline(always)]
fn held_index(f: f64, last: f64) -> f64 {
    let g = if f > 0.0 { f } else { 0.0 };
    if g < last {
        g
    } else {
        last
    }
}

/// The last segment's index, `n − 2`, of an evenly spaced axis of `n ≥ 2` nodes (0 for
/// fewer), as a float in `[0, i32::MAX]`: what [`LastSegment::floor`]'s conversion rests on,
/// hence built only here.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LastSegment(f64);

impl LastSegment {
    /// The last segment of `n` nodes (held to `i32::MAX`).
    #[inline]
    pub fn of(n: usize) -> Self {
        LastSegment(n.saturating_sub(2).min(i32::MAX as usize) as f64)
    }

    /// `(f as i32).max(0).min(last)`, the same integer for every `f` (NaN gives 0), but in
    /// vector lanes: the operand is held to `[0, last]` first, so the conversion needs no
    /// saturation, where the saturating cast's NaN test keeps a loop in scalar code.
    #[inline(always)]
    #[allow(
        unsafe_code,
        reason = "a conversion without saturation, so that the loop vectorises"
    )]
    pub fn floor(self, f: f64) -> i32 {
        let g = held_index(f, self.0);
        // SAFETY: `held_index` returns 0 for a NaN `f` and `self.0` is not NaN, so `g` is
        // not NaN; it lies in `[0, self.0] ⊂ [0, i32::MAX]` (`of`), so its truncation fits.
        unsafe { g.to_int_unchecked::<i32>() }
    }
}

/// `⌊f⌋` held to `[0, last]` (NaN gives 0), as an index and as a float: the segment
/// holding `f` on an evenly spaced axis ([`LastSegment::floor`]).
#[inline(always)]
fn segment_index(f: f64, last: LastSegment) -> (usize, f64) {
    // `floor` gives an `i` in `[0, last]`, non-negative: the same value as a `u32`, whose
    // range lets the look-ups' bounds checks go.
    let i = last.floor(f) as u32;
    (i as usize, f64::from(i))
}

impl AxisRef<'_> {
    /// Segment index `i` (0 ≤ i ≤ n−2) and fraction `t` so that
    /// `x = (1−t)·x_i + t·x_{i+1}`. With `clamp`, `x` is first held inside the axis and
    /// `t ∈ [0, 1]`; otherwise `t` may lie outside `[0, 1]` (linear extrapolation).
    #[inline(always)]
    pub fn locate(&self, x: f64, clamp: bool) -> (usize, f64) {
        let n = self.nodes.len();
        let x = if clamp {
            hold(x, self.nodes[0], self.nodes[n - 1])
        } else {
            x
        };
        self.locate_extrapolating(x)
    }

    /// [`AxisRef::locate`] without holding `x` inside the axis.
    #[inline(always)]
    fn locate_extrapolating(&self, x: f64) -> (usize, f64) {
        match self.uniform {
            Some(u) => u.locate(x),
            None => {
                let n = self.nodes.len();
                let i = self.nodes[1..n - 1]
                    .partition_point(|&node| node <= x)
                    .min(n - 2);
                let (a, b) = (self.nodes[i], self.nodes[i + 1]);
                (i, (x - a) / (b - a))
            }
        }
    }

    /// Linear interpolation of `values` (one per node) at `x`.
    #[inline(always)]
    pub fn interp(&self, values: &[f64], x: f64, clamp: bool) -> f64 {
        debug_assert_eq!(values.len(), self.nodes.len());
        let (i, t) = self.locate(x, clamp);
        lerp(values, i, t)
    }

    /// Slope d(values)/dx of the segment holding `x` (zero outside the axis when
    /// clamping).
    #[inline(always)]
    pub fn slope(&self, values: &[f64], x: f64, clamp: bool) -> f64 {
        if clamp && (x < self.nodes[0] || x > self.nodes[self.nodes.len() - 1]) {
            return 0.0;
        }
        let (i, _) = self.locate(x, clamp);
        (values[i + 1] - values[i]) / (self.nodes[i + 1] - self.nodes[i])
    }
}

/// `y(x)` on borrowed data, piecewise linear; `clamp` false continues the end segments.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Table1Ref<'a> {
    /// The axis.
    pub x: AxisRef<'a>,
    /// One value per node.
    pub y: &'a [f64],
    /// Hold the end values outside the axis (else extrapolate linearly).
    pub clamp: bool,
}

impl Table1Ref<'_> {
    /// Value at `x`.
    #[inline(always)]
    pub fn eval(&self, x: f64) -> f64 {
        self.x.interp(self.y, x, self.clamp)
    }
}

/// `z(x, y)` on borrowed data, bilinear; `z[i·ny + j] = z(x_i, y_j)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Table2Ref<'a> {
    /// First axis.
    pub x: AxisRef<'a>,
    /// Second axis.
    pub y: AxisRef<'a>,
    /// Values, row by row.
    pub z: &'a [f64],
    /// Hold the edge values outside the axes (else extrapolate linearly).
    pub clamp: bool,
}

impl Table2Ref<'_> {
    /// Bilinear value at `(x, y)`.
    #[inline]
    pub fn eval(&self, x: f64, y: f64) -> f64 {
        let (i, s) = self.x.locate(x, self.clamp);
        let (j, t) = self.y.locate(y, self.clamp);
        let ny = self.y.nodes.len();
        let z00 = self.z[i * ny + j];
        let z01 = self.z[i * ny + j + 1];
        let z10 = self.z[(i + 1) * ny + j];
        let z11 = self.z[(i + 1) * ny + j + 1];
        let a = z00 + t * (z01 - z00);
        let b = z10 + t * (z11 - z10);
        a + s * (b - a)
    }

    /// Fills `out` (one value per `y` node) with `z(x, y_j)`: the table cut at a fixed
    /// `x`. Interpolating the cut in `y` gives exactly [`Table2Ref::eval`].
    #[inline]
    pub fn cut_at_x(&self, x: f64, out: &mut [f64]) {
        let ny = self.y.nodes.len();
        let (i, s) = self.x.locate(x, self.clamp);
        let (row0, row1) = (
            &self.z[i * ny..(i + 1) * ny],
            &self.z[(i + 1) * ny..(i + 2) * ny],
        );
        for ((o, &a), &b) in out.iter_mut().zip(row0).zip(row1) {
            *o = a + s * (b - a);
        }
    }
}

/// A curve of one variable: the one operation the plant's per-candidate code needs, so
/// that it runs on a [`Cut`], a [`SearchCut`] or an [`EvenCut`] alike.
pub trait Curve {
    /// Value at `x`, clamped to the axis.
    fn at(&self, x: f64) -> f64;

    /// `out[k] = self.at(x[k])` for each `k < min(x.len(), out.len())`, the same bits: the
    /// search's look-ups for a chunk of candidates at once. [`EvenCut`]'s runs in vector
    /// lanes.
    #[inline(always)]
    fn at_each(&self, x: &[f64], out: &mut [f64]) {
        for (o, &x) in out.iter_mut().zip(x) {
            *o = self.at(x);
        }
    }
}

/// Look-ups [`EvenCut::at_each`] does per pass (its scratch lives on the stack).
const BLOCK: usize = crate::minimiser::CHUNK;

impl Curve for Cut<'_> {
    #[inline(always)]
    fn at(&self, x: f64) -> f64 {
        Cut::at(self, x)
    }
}

impl Curve for SearchCut<'_> {
    #[inline(always)]
    fn at(&self, x: f64) -> f64 {
        SearchCut::at(self, x)
    }
}

impl Curve for EvenCut<'_> {
    #[inline(always)]
    fn at(&self, x: f64) -> f64 {
        EvenCut::at(self, x)
    }

    #[inline(always)]
    fn at_each(&self, x: &[f64], out: &mut [f64]) {
        EvenCut::at_each(self, x, out)
    }
}

/// A map cut at one step (values on the nodes of `axis`), interpolated in one dimension.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cut<'a> {
    /// The axis of the cut.
    pub axis: AxisRef<'a>,
    /// One value per node.
    pub values: &'a [f64],
}

impl<'a> Cut<'a> {
    /// The cut with its axis's ends read once, for a run of look-ups.
    #[inline(always)]
    pub fn prepared(&self) -> SearchCut<'a> {
        let n = self.axis.nodes.len();
        SearchCut {
            cut: *self,
            lo: self.axis.nodes[0],
            hi: self.axis.nodes[n - 1],
        }
    }
}

/// A [`Cut`] with its axis's ends at hand: [`Cut::at`]'s bits in fewer instructions,
/// for the search's look-ups (one per candidate).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SearchCut<'a> {
    cut: Cut<'a>,
    lo: f64,
    hi: f64,
}

impl<'a> SearchCut<'a> {
    /// The cut as an [`EvenCut`] when its axis is evenly spaced and has one value per node
    /// (its last segment, `n − 2`, is the last the values hold: what [`EvenCut::at`]'s
    /// unchecked look-up rests on).
    #[inline(always)]
    pub fn even(&self) -> Option<EvenCut<'a>> {
        let u = self.cut.axis.uniform?;
        let n = self.cut.values.len();
        (n >= 2 && u.last.0 == (n - 2) as f64).then_some(EvenCut {
            values: self.cut.values,
            lo: self.lo,
            hi: self.hi,
            u,
        })
    }

    /// Value at `x`, clamped to the axis: [`Cut::at`].
    #[inline(always)]
    pub fn at(&self, x: f64) -> f64 {
        let (i, t) = self
            .cut
            .axis
            .locate_extrapolating(hold(x, self.lo, self.hi));
        lerp(self.cut.values, i, t)
    }
}

/// A [`SearchCut`] on an evenly spaced axis, known to be so: the look-up without the
/// test of the axis's kind (the search's inner loops, where it is the same for every
/// candidate). [`Cut::at`]'s bits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EvenCut<'a> {
    values: &'a [f64],
    lo: f64,
    hi: f64,
    u: Uniform,
}

impl EvenCut<'_> {
    /// Value at `x`, clamped to the axis: [`Cut::at`]'s bits, without a bounds check (so
    /// that a loop over candidates has no exit and may run in vector lanes).
    #[inline(always)]
    #[allow(
        unsafe_code,
        reason = "unchecked reads of a segment its constructor proved in range"
    )]
    pub fn at(&self, x: f64) -> f64 {
        let (i, t) = self.u.locate(hold(x, self.lo, self.hi));
        // SAFETY: `locate` gives `i ≤ last` ([`segment_index`] holds it there), and
        // [`SearchCut::even`], the only constructor, checked `last = values.len() − 2`:
        // `i` and `i + 1` are both indices of `values`.
        let (a, b) = unsafe {
            (
                *self.values.get_unchecked(i),
                *self.values.get_unchecked(i + 1),
            )
        };
        a + t * (b - a)
    }

    /// [`EvenCut::at`] of each `x[k]` into `out[k]`, `k < min(x.len(), out.len())`, the same
    /// bits, in three passes a block at a time: locate every point (vector lanes), read
    /// every point's two values (the one scalar pass: a gather), interpolate (vector lanes).
    /// One look-up after another, the loads wait for the location and the arithmetic for the
    /// loads; this way each pass runs at the processor's throughput.
    #[inline(always)]
    #[allow(
        unsafe_code,
        reason = "unchecked reads of a segment its constructor proved in range"
    )]
    pub fn at_each(&self, x: &[f64], out: &mut [f64]) {
        let (mut seg, mut t) = ([0i32; BLOCK], [0.0; BLOCK]);
        let (mut a, mut b) = ([0.0; BLOCK], [0.0; BLOCK]);
        let u = self.u;
        for (x, out) in x.chunks(BLOCK).zip(out.chunks_mut(BLOCK)) {
            let m = x.len().min(out.len());
            for k in 0..m {
                // [`Uniform::locate`] with the index kept as an `i32`, which both builds
                // convert in vector lanes: the same index and fraction.
                let f = (hold(x[k], self.lo, self.hi) - u.x0) * u.inv_dx;
                let i = u.last.floor(f);
                (seg[k], t[k]) = (i, f - f64::from(i));
            }
            for k in 0..m {
                let i = seg[k] as usize;
                // SAFETY: as in [`EvenCut::at`]: `i ≤ last = values.len() − 2`.
                (a[k], b[k]) = unsafe {
                    (
                        *self.values.get_unchecked(i),
                        *self.values.get_unchecked(i + 1),
                    )
                };
            }
            for k in 0..m {
                out[k] = a[k] + t[k] * (b[k] - a[k]);
            }
        }
    }
}

impl Cut<'_> {
    /// Value at `x`, clamped to the axis.
    #[inline(always)]
    pub fn at(&self, x: f64) -> f64 {
        self.axis.interp(self.values, x, true)
    }

    /// Slope of the segment holding `x`, zero outside the axis.
    #[inline(always)]
    pub fn slope(&self, x: f64) -> f64 {
        self.axis.slope(self.values, x, true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn even_and_uneven_axes_locate_alike() {
        let nodes = [0.0, 1.0, 2.0, 3.0];
        let even = AxisRef {
            nodes: &nodes,
            uniform: Some(Uniform::new(0.0, 1.0, nodes.len())),
        };
        let uneven = AxisRef {
            nodes: &nodes,
            uniform: None,
        };
        let v = [0.0, 10.0, 40.0, 90.0];
        for x in [-1.0, 0.0, 0.25, 1.5, 2.999, 3.0, 7.0] {
            for clamp in [true, false] {
                assert_eq!(
                    even.interp(&v, x, clamp),
                    uneven.interp(&v, x, clamp),
                    "x = {x}"
                );
            }
        }
        assert_eq!(even.interp(&v, 1.5, true), 25.0);
        assert_eq!(even.interp(&v, 4.0, false), 140.0);
        assert_eq!(even.slope(&v, 2.5, true), 50.0);
        assert_eq!(even.slope(&v, 5.0, true), 0.0);
        for axis in [even, uneven] {
            let cut = Cut { axis, values: &v };
            let p = cut.prepared();
            assert_eq!(p.even().is_some(), axis.uniform.is_some());
            for x in [-1.0, 0.0, 0.25, 1.5, 2.999, 3.0, 7.0, f64::NAN] {
                assert_eq!(p.at(x).to_bits(), cut.at(x).to_bits(), "x = {x}");
                if let Some(e) = p.even() {
                    assert_eq!(e.at(x).to_bits(), cut.at(x).to_bits(), "x = {x}");
                }
            }
        }
        // An even axis whose node count is not the values' gives no unchecked look-up:
        // fewer values than nodes would be read past their end.
        for (n_axis, n_values) in [(4, 3), (5, 4), (3, 4), (4, 1)] {
            let axis = AxisRef {
                nodes: &nodes[..n_axis.min(4)],
                uniform: Some(Uniform::new(0.0, 1.0, n_axis)),
            };
            let cut = Cut {
                axis,
                values: &v[..n_values],
            };
            assert!(
                cut.prepared().even().is_none(),
                "{n_axis} nodes, {n_values} values"
            );
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(1000))]
        /// A chunk of look-ups at once gives each look-up's bits, on even and uneven axes,
        /// for points inside, outside and at the axis's ends, NaN among them, and lengths
        /// that cross the block of 32.
        #[test]
        fn at_each_is_at_for_each_point(
            xs in proptest::collection::vec(
                proptest::prop_oneof![
                    -2.0f64..5.0,
                    proptest::strategy::Just(0.0),
                    proptest::strategy::Just(3.0),
                    proptest::strategy::Just(f64::NAN),
                    proptest::strategy::Just(f64::INFINITY),
                ],
                0..80,
            ),
        ) {
            let nodes = [0.0, 1.0, 2.0, 3.0];
            let v = [0.5, 10.0, 40.0, 90.0];
            let mut out = [f64::NAN; 80];
            for uniform in [Some(Uniform::new(0.0, 1.0, 4)), None] {
                let cut = Cut { axis: AxisRef { nodes: &nodes, uniform }, values: &v };
                let p = cut.prepared();
                p.at_each(&xs, &mut out);
                for (k, &x) in xs.iter().enumerate() {
                    proptest::prop_assert_eq!(out[k].to_bits(), cut.at(x).to_bits(), "x = {}", x);
                }
                if let Some(e) = p.even() {
                    out.fill(f64::NAN);
                    e.at_each(&xs, &mut out);
                    for (k, &x) in xs.iter().enumerate() {
                        proptest::prop_assert_eq!(out[k].to_bits(), cut.at(x).to_bits(), "x = {}", x);
                    }
                    // Only the points given are written.
                    proptest::prop_assert!(out[xs.len()..].iter().all(|o| o.is_nan()));
                }
            }
        }
    }

    /// The saturating conversion `segment_index` replaces.
    fn reference(f: f64, last: f64) -> usize {
        ((f as i32).max(0) as usize).min(last as usize)
    }

    #[test]
    fn segment_index_is_the_clamped_floor() {
        let specials = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -0.0,
            0.0,
            -0.5,
            -1.0,
            0.999_999_999_999_999_9,
            1.0,
            4.999_999,
            5.0,
            5.000_001,
            1e12,
            -1e12,
            f64::MAX,
            f64::MIN_POSITIVE,
        ];
        for n in [2, 3, 7, 1002] {
            let (seg, last) = (LastSegment::of(n), (n - 2) as f64);
            for &f in &specials {
                let (i, i_f) = segment_index(f, seg);
                assert_eq!(i, reference(f, last), "f = {f}, last = {last}");
                assert_eq!(i_f, i as f64);
            }
            for k in 0..20_000 {
                let f = -3.0 + k as f64 * 1.37e-3 * (1.0 + last);
                assert_eq!(segment_index(f, seg).0, reference(f, last), "f = {f}");
            }
        }
        let huge = Uniform::new(0.0, 1.0, usize::MAX);
        assert_eq!(segment_index(1e300, huge.last).0, i32::MAX as usize);
        assert_eq!(Uniform::new(0.0, 1.0, 1).last.0, 0.0);
    }

    #[test]
    fn last_segment_floor_is_the_saturating_cast_held() {
        let specials = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -0.0,
            -0.999,
            0.999_999_999_999_999_9,
            2.0,
            2.5,
            1e300,
            -1e300,
        ];
        for n in [0, 1, 2, 3, 4, 1001, usize::MAX] {
            let last = LastSegment::of(n);
            let top = n.saturating_sub(2).min(i32::MAX as usize) as i32;
            for &f in &specials {
                assert_eq!(
                    last.floor(f),
                    (f as i32).max(0).min(top),
                    "f = {f}, n = {n}"
                );
            }
            for k in 0..5000 {
                let f = -3.0 + k as f64 * 1.37e-3 * (1.0 + top.min(2000) as f64);
                assert_eq!(
                    last.floor(f),
                    (f as i32).max(0).min(top),
                    "f = {f}, n = {n}"
                );
            }
        }
    }

    #[test]
    fn held_index_is_max_then_min() {
        let fs = [
            f64::NAN,
            -f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -0.0,
            0.0,
            -1e-300,
            1e-300,
            0.5,
            2.999_999_999_999_999_6,
            3.0,
            3.000_000_000_000_000_4,
            1e300,
            -1e300,
        ];
        for last in [0.0, 1.0, 3.0, i32::MAX as f64] {
            for &f in &fs {
                let (got, want) = (held_index(f, last), f.max(0.0).min(last));
                // Equal values, and so equal indices; a zero's sign is the only freedom.
                assert!(
                    got == want && !got.is_nan(),
                    "f = {f}, last = {last}: {got} against {want}"
                );
                assert_eq!(got as i64, want as i64);
            }
        }
    }
}
