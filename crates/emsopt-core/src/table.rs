//! Look-up tables: 1-D and 2-D, linear / bilinear, validated once when built.
//!
//! Axes are checked to be finite and strictly increasing and values to be finite when a
//! table is built; after that, evaluation does no checking beyond the out-of-range policy.
//! An axis whose nodes are evenly spaced (to 1e-9 of its span) is located in O(1),
//! otherwise by binary search.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// What a table does with an argument outside its axis.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OutOfRange {
    /// Hold the value at the nearest end node.
    #[default]
    Clamp,
    /// Continue the first or last segment linearly.
    Extrapolate,
    /// Refuse: [`Table1::try_eval`] and [`Table2::try_eval`] return an error. The plain
    /// `eval` clamps, for callers that have checked the range before the hot path.
    Error,
}

/// A strictly increasing axis.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    nodes: Vec<f64>,
    /// The location figures when the nodes are evenly spaced.
    uniform: Option<emsopt_controller::table::Uniform>,
}

impl Axis {
    /// Builds an axis, checking it has at least two finite, strictly increasing nodes.
    pub fn new(table: &str, axis: &str, nodes: Vec<f64>) -> Result<Self> {
        let bad = |problem: String| Error::Table {
            table: table.to_string(),
            problem,
        };
        if nodes.len() < 2 {
            return Err(bad(format!(
                "axis '{axis}' has {} node(s); at least 2 are needed",
                nodes.len()
            )));
        }
        for (i, &x) in nodes.iter().enumerate() {
            if !x.is_finite() {
                return Err(bad(format!(
                    "axis '{axis}' node {i} is {x}; nodes must be finite"
                )));
            }
            if i > 0 && x <= nodes[i - 1] {
                return Err(bad(format!(
                    "axis '{axis}' is not strictly increasing: node {i} = {x} follows {}; sort the rows and remove duplicates",
                    nodes[i - 1]
                )));
            }
        }
        let n = nodes.len();
        let (x0, xn) = (nodes[0], nodes[n - 1]);
        let dx = (xn - x0) / (n - 1) as f64;
        let tol = 1e-9 * (xn - x0);
        let even = nodes
            .iter()
            .enumerate()
            .all(|(i, &x)| (x - (x0 + i as f64 * dx)).abs() <= tol);
        Ok(Axis {
            uniform: even.then(|| emsopt_controller::table::Uniform::new(x0, dx, n)),
            nodes,
        })
    }

    /// The nodes.
    pub fn nodes(&self) -> &[f64] {
        &self.nodes
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Always false: an axis has at least two nodes.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// First node.
    pub fn min(&self) -> f64 {
        self.nodes[0]
    }

    /// Last node.
    pub fn max(&self) -> f64 {
        self.nodes[self.nodes.len() - 1]
    }

    /// The axis as borrowed data, for the interpolation kernel
    /// ([`emsopt_controller::table::AxisRef`]).
    #[inline(always)]
    pub fn as_ref(&self) -> emsopt_controller::table::AxisRef<'_> {
        emsopt_controller::table::AxisRef {
            nodes: &self.nodes,
            uniform: self.uniform,
        }
    }

    /// Segment index `i` (0 ≤ i ≤ n−2) and fraction `t` so that
    /// `x = (1−t)·x_i + t·x_{i+1}` ([`emsopt_controller::table::AxisRef::locate`]).
    #[inline(always)]
    pub fn locate(&self, x: f64, clamp: bool) -> (usize, f64) {
        self.as_ref().locate(x, clamp)
    }

    /// Linear interpolation of `values` (one per node) at `x`.
    #[inline(always)]
    pub fn interp(&self, values: &[f64], x: f64, clamp: bool) -> f64 {
        self.as_ref().interp(values, x, clamp)
    }

    /// Slope d(values)/dx of the segment holding `x` (zero outside the axis when
    /// clamping).
    #[inline(always)]
    pub fn slope(&self, values: &[f64], x: f64, clamp: bool) -> f64 {
        self.as_ref().slope(values, x, clamp)
    }

    fn check(&self, table: &str, axis: &'static str, x: f64) -> Result<()> {
        if x.is_finite() && x >= self.min() && x <= self.max() {
            Ok(())
        } else {
            Err(Error::OutOfRange {
                table: table.to_string(),
                axis,
                value: x,
                min: self.min(),
                max: self.max(),
            })
        }
    }
}

fn check_values(table: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(Error::Table {
            table: table.to_string(),
            problem: format!("value {i} is {}; values must be finite", values[i]),
        }),
        None => Ok(()),
    }
}

/// `y(x)`, piecewise linear.
#[derive(Clone, Debug, PartialEq)]
pub struct Table1 {
    name: String,
    x: Axis,
    y: Vec<f64>,
    policy: OutOfRange,
}

impl Table1 {
    /// Builds and validates a table: `x` strictly increasing, `y` the same length, all finite.
    pub fn new(name: &str, x: Vec<f64>, y: Vec<f64>, policy: OutOfRange) -> Result<Self> {
        let x = Axis::new(name, "x", x)?;
        if y.len() != x.len() {
            return Err(Error::Table {
                table: name.to_string(),
                problem: format!("{} x nodes but {} values", x.len(), y.len()),
            });
        }
        check_values(name, &y)?;
        Ok(Table1 {
            name: name.to_string(),
            x,
            y,
            policy,
        })
    }

    /// The table's name, used in error messages.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The axis.
    pub fn axis(&self) -> &Axis {
        &self.x
    }

    /// The values at the nodes.
    pub fn values(&self) -> &[f64] {
        &self.y
    }

    /// The out-of-range policy.
    pub fn policy(&self) -> OutOfRange {
        self.policy
    }

    /// Value at `x`: clamped, or extrapolated if the policy says so.
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        self.as_ref().eval(x)
    }

    /// The table as borrowed data ([`emsopt_controller::table::Table1Ref`]), the form the
    /// controller evaluates.
    #[inline(always)]
    pub fn as_ref(&self) -> emsopt_controller::table::Table1Ref<'_> {
        emsopt_controller::table::Table1Ref {
            x: self.x.as_ref(),
            y: &self.y,
            clamp: self.policy != OutOfRange::Extrapolate,
        }
    }

    /// Value at `x`, or an error if `x` is outside the axis and the policy is `error`.
    pub fn try_eval(&self, x: f64) -> Result<f64> {
        if self.policy == OutOfRange::Error {
            self.x.check(&self.name, "x", x)?;
        }
        Ok(self.eval(x))
    }

    /// A copy with every value multiplied by `factor`.
    pub fn scaled(&self, factor: f64) -> Self {
        let mut t = self.clone();
        t.y.iter_mut().for_each(|v| *v *= factor);
        t
    }
}

/// `z(x, y)`, bilinear; `z` is stored row by row: `z[i·ny + j] = z(x_i, y_j)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Table2 {
    name: String,
    x: Axis,
    y: Axis,
    z: Vec<f64>,
    policy: OutOfRange,
}

impl Table2 {
    /// Builds and validates a table: both axes strictly increasing, `z` of size nx·ny, finite.
    pub fn new(
        name: &str,
        x: Vec<f64>,
        y: Vec<f64>,
        z: Vec<f64>,
        policy: OutOfRange,
    ) -> Result<Self> {
        let x = Axis::new(name, "x", x)?;
        let y = Axis::new(name, "y", y)?;
        if z.len() != x.len() * y.len() {
            return Err(Error::Table {
                table: name.to_string(),
                problem: format!(
                    "{} x nodes × {} y nodes need {} values, found {}",
                    x.len(),
                    y.len(),
                    x.len() * y.len(),
                    z.len()
                ),
            });
        }
        check_values(name, &z)?;
        Ok(Table2 {
            name: name.to_string(),
            x,
            y,
            z,
            policy,
        })
    }

    /// The table's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// First axis.
    pub fn x_axis(&self) -> &Axis {
        &self.x
    }

    /// Second axis.
    pub fn y_axis(&self) -> &Axis {
        &self.y
    }

    /// Values, row by row.
    pub fn values(&self) -> &[f64] {
        &self.z
    }

    /// Value at the node `(i, j)`.
    pub fn node(&self, i: usize, j: usize) -> f64 {
        self.z[i * self.y.len() + j]
    }

    /// Bilinear value at `(x, y)`, clamped or extrapolated per the policy.
    #[inline]
    pub fn eval(&self, x: f64, y: f64) -> f64 {
        self.as_ref().eval(x, y)
    }

    /// The table as borrowed data ([`emsopt_controller::table::Table2Ref`]).
    #[inline(always)]
    pub fn as_ref(&self) -> emsopt_controller::table::Table2Ref<'_> {
        emsopt_controller::table::Table2Ref {
            x: self.x.as_ref(),
            y: self.y.as_ref(),
            z: &self.z,
            clamp: self.policy != OutOfRange::Extrapolate,
        }
    }

    /// Value at `(x, y)`, or an error outside the axes when the policy is `error`.
    pub fn try_eval(&self, x: f64, y: f64) -> Result<f64> {
        if self.policy == OutOfRange::Error {
            self.x.check(&self.name, "x", x)?;
            self.y.check(&self.name, "y", y)?;
        }
        Ok(self.eval(x, y))
    }

    /// Fills `out` (length ny) with `z(x, y_j)` for every node `y_j`: the table cut at a
    /// fixed `x`, to be interpolated with [`Axis::interp`] on [`Table2::y_axis`].
    /// Interpolating the cut in `y` gives exactly [`Table2::eval`].
    pub fn cut_at_x(&self, x: f64, out: &mut [f64]) {
        debug_assert_eq!(out.len(), self.y.len());
        self.as_ref().cut_at_x(x, out);
    }

    /// Whether the policy clamps (rather than extrapolates) along `y`.
    pub fn clamps(&self) -> bool {
        self.policy != OutOfRange::Extrapolate
    }

    /// The out-of-range policy.
    pub fn policy(&self) -> OutOfRange {
        self.policy
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn rejects_bad_axes_and_values() {
        assert!(Table1::new("t", vec![0.0, 0.0], vec![1.0, 2.0], OutOfRange::Clamp).is_err());
        assert!(Table1::new("t", vec![1.0, 0.0], vec![1.0, 2.0], OutOfRange::Clamp).is_err());
        assert!(Table1::new("t", vec![0.0], vec![1.0], OutOfRange::Clamp).is_err());
        assert!(Table1::new("t", vec![0.0, 1.0], vec![1.0], OutOfRange::Clamp).is_err());
        let e =
            Table1::new("t", vec![0.0, 1.0], vec![1.0, f64::NAN], OutOfRange::Clamp).unwrap_err();
        assert!(e.to_string().contains("value 1 is NaN"), "{e}");
        assert!(Table2::new(
            "t",
            vec![0.0, 1.0],
            vec![0.0, 1.0],
            vec![0.0; 3],
            OutOfRange::Clamp
        )
        .is_err());
    }

    #[test]
    fn policies() {
        let c = Table1::new("c", vec![0.0, 1.0], vec![0.0, 2.0], OutOfRange::Clamp).unwrap();
        let e = Table1::new("e", vec![0.0, 1.0], vec![0.0, 2.0], OutOfRange::Extrapolate).unwrap();
        let r = Table1::new("r", vec![0.0, 1.0], vec![0.0, 2.0], OutOfRange::Error).unwrap();
        assert_eq!(c.eval(2.0), 2.0);
        assert_eq!(c.eval(-1.0), 0.0);
        assert_eq!(e.eval(2.0), 4.0);
        assert_eq!(e.eval(-1.0), -2.0);
        assert!(r.try_eval(2.0).is_err());
        assert!(r.try_eval(f64::NAN).is_err());
        assert_eq!(r.try_eval(0.5).unwrap(), 1.0);
    }

    #[test]
    fn uneven_axis_located_by_search() {
        let t = Table1::new(
            "u",
            vec![0.0, 1.0, 3.0, 7.0],
            vec![0.0, 1.0, 3.0, 7.0],
            OutOfRange::Clamp,
        )
        .unwrap();
        assert!(t.axis().uniform.is_none());
        for x in [0.0, 0.5, 1.0, 2.0, 3.0, 5.5, 7.0] {
            assert!((t.eval(x) - x).abs() < 1e-12);
        }
    }

    fn increasing(n: usize) -> impl Strategy<Value = Vec<f64>> {
        prop::collection::vec(0.01f64..10.0, n).prop_map(|steps| {
            let mut acc = -5.0;
            steps
                .into_iter()
                .map(|s| {
                    acc += s;
                    acc
                })
                .collect()
        })
    }

    proptest! {
        #[test]
        fn nodes_are_reproduced(x in increasing(6), y in prop::collection::vec(-100.0f64..100.0, 6)) {
            let t = Table1::new("p", x.clone(), y.clone(), OutOfRange::Clamp).unwrap();
            for (xi, yi) in x.iter().zip(&y) {
                prop_assert!((t.eval(*xi) - yi).abs() <= 1e-9 * (1.0 + yi.abs()));
            }
        }

        #[test]
        fn bilinear_data_is_exact(x in increasing(4), y in increasing(5),
                                  a in -3.0f64..3.0, b in -3.0f64..3.0, c in -3.0f64..3.0, d in -3.0f64..3.0,
                                  u in 0.0f64..1.0, v in 0.0f64..1.0) {
            let f = |x: f64, y: f64| a + b * x + c * y + d * x * y;
            let z: Vec<f64> = x.iter().flat_map(|&xi| y.iter().map(move |&yj| f(xi, yj))).collect();
            let t = Table2::new("p", x.clone(), y.clone(), z, OutOfRange::Clamp).unwrap();
            let xq = x[0] + u * (x[3] - x[0]);
            let yq = y[0] + v * (y[4] - y[0]);
            prop_assert!((t.eval(xq, yq) - f(xq, yq)).abs() < 1e-9 * (1.0 + f(xq, yq).abs()));
            let mut cut = vec![0.0; 5];
            t.cut_at_x(xq, &mut cut);
            prop_assert!((t.y_axis().interp(&cut, yq, true) - t.eval(xq, yq)).abs() < 1e-9);
        }

        #[test]
        fn monotone_data_stays_monotone(x in increasing(7), mut y in prop::collection::vec(-50.0f64..50.0, 7),
                                        q in prop::collection::vec(-20.0f64..60.0, 2..20)) {
            y.sort_by(|a, b| a.partial_cmp(b).unwrap());
            let t = Table1::new("m", x, y, OutOfRange::Clamp).unwrap();
            let mut q = q;
            q.sort_by(|a, b| a.partial_cmp(b).unwrap());
            for w in q.windows(2) {
                prop_assert!(t.eval(w[0]) <= t.eval(w[1]) + 1e-12);
            }
        }
    }
}
