//! Table interpolation on borrowed data: the kernel every emsopt table runs (core's owned
//! tables delegate here), usable on an ECU with maps in flash.

/// A strictly increasing axis over borrowed nodes (validated by whoever built it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisRef<'a> {
    /// The nodes, at least two, strictly increasing.
    pub nodes: &'a [f64],
    /// `(first node, 1 / spacing)` when the nodes are evenly spaced: O(1) location.
    pub uniform: Option<(f64, f64)>,
}

impl AxisRef<'_> {
    /// Segment index `i` (0 ≤ i ≤ n−2) and fraction `t` so that
    /// `x = (1−t)·x_i + t·x_{i+1}`. With `clamp`, `x` is first held inside the axis and
    /// `t ∈ [0, 1]`; otherwise `t` may lie outside `[0, 1]` (linear extrapolation).
    #[inline(always)]
    pub fn locate(&self, x: f64, clamp: bool) -> (usize, f64) {
        let n = self.nodes.len();
        let x = if clamp {
            x.clamp(self.nodes[0], self.nodes[n - 1])
        } else {
            x
        };
        match self.uniform {
            Some((x0, inv_dx)) => {
                // Even spacing: the fraction follows from the index without a division.
                let f = (x - x0) * inv_dx;
                // `as i32` saturates and maps NaN to 0; one conversion instruction, where
                // `as usize` needs two.
                let i = ((f as i32).max(0) as usize).min(n - 2);
                (i, f - i as f64)
            }
            None => {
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
        let w = &values[i..i + 2];
        w[0] + t * (w[1] - w[0])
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

/// A map cut at one step (values on the nodes of `axis`), interpolated in one dimension.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cut<'a> {
    /// The axis of the cut.
    pub axis: AxisRef<'a>,
    /// One value per node.
    pub values: &'a [f64],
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
            uniform: Some((0.0, 1.0)),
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
    }
}
