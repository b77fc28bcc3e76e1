//! Figures of a sweep: fuel saving against each swept key (one curve per strategy, the mean
//! over the other keys), RT's gap to OPTI likewise, and heat maps when two numeric keys are
//! swept. A key with more than [`MAX_LEVELS`] distinct numbers (a sampled design) is drawn in
//! [`BINS`] bins of equal width. Every figure is one pass over the records per strategy.

use crate::figure::{strategy_color, Body, Figure, Line, Panel};
use crate::figures::{axis_label, PANEL_PX, WIDTH_PX};
use emsopt_core::strategy::{Method, Strategy};
use emsopt_io::sweep::{Digest, Field};

/// Strategies with a value of `field` that are not baselines, by index, in first-seen order.
fn strategies(d: &Digest, field: Field) -> Vec<u32> {
    let mut out: Vec<u32> = Vec::new();
    for r in &d.rows {
        for s in &r.strategies {
            if s.get(field).is_none() || out.contains(&s.name) {
                continue;
            }
            let baseline =
                Strategy::from_name(d.name(s.name)).is_some_and(|s| s.method == Method::Baseline);
            if !baseline {
                out.push(s.name);
            }
        }
    }
    out
}

/// An axis with more distinct numeric values than this (a sampled or random design, where
/// every point has its own) is drawn in [`BINS`] bins of equal width instead.
pub const MAX_LEVELS: usize = 40;
/// Bins of a continuous axis.
pub const BINS: usize = 20;

/// The levels of an axis: its distinct values in sweep order (or, past [`MAX_LEVELS`]
/// numeric values, [`BINS`] bins of equal width, named by their centres), their numbers when
/// all are numeric, and each record's level. One pass over the records, hashing the values.
struct Levels {
    names: Vec<String>,
    nums: Option<Vec<f64>>,
    of_record: Vec<Option<usize>>,
    binned: bool,
}

fn levels(d: &Digest, axis: usize) -> Levels {
    let mut names: Vec<String> = Vec::new();
    let mut nums: Vec<Option<f64>> = Vec::new();
    let mut index: std::collections::HashMap<&str, usize> = Default::default();
    let mut of_record = Vec::with_capacity(d.rows.len());
    for r in &d.rows {
        of_record.push(r.values[axis].as_ref().map(|v| {
            *index.entry(v.text.as_str()).or_insert_with(|| {
                names.push(v.text.clone());
                nums.push(v.number);
                names.len() - 1
            })
        }));
    }
    let nums: Option<Vec<f64>> = nums.into_iter().collect();
    match nums {
        Some(xs) if xs.len() > MAX_LEVELS => {
            let lo = xs.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let width = (hi - lo) / BINS as f64;
            let bin = |x: f64| (((x - lo) / width) as usize).min(BINS - 1);
            let centres: Vec<f64> = (0..BINS).map(|k| lo + width * (k as f64 + 0.5)).collect();
            Levels {
                names: centres.iter().map(|c| format!("{c:.4}")).collect(),
                of_record: of_record.iter().map(|l| l.map(|i| bin(xs[i]))).collect(),
                nums: Some(centres),
                binned: true,
            }
        }
        nums => Levels {
            names,
            nums,
            of_record,
            binned: false,
        },
    }
}

/// Mean of `field` of `strategy` at each level (NaN where a level has none), in one pass,
/// the values summed in record order.
fn means(d: &Digest, levels: &Levels, strategy: u32, field: Field) -> Vec<f64> {
    let mut sum = vec![0.0; levels.names.len()];
    let mut count = vec![0usize; levels.names.len()];
    for (r, l) in d.rows.iter().zip(&levels.of_record) {
        if let (Some(l), Some(v)) = (l, r.get(strategy, field)) {
            sum[*l] += v;
            count[*l] += 1;
        }
    }
    sum.iter()
        .zip(&count)
        .map(|(s, &n)| if n == 0 { f64::NAN } else { s / n as f64 })
        .collect()
}

fn versus(d: &Digest, axis_index: usize, field: Field, what: &str, stem: &str) -> Option<Figure> {
    let names = strategies(d, field);
    if names.is_empty() {
        return None;
    }
    let axis = d.axes[axis_index].as_str();
    let levels = levels(d, axis_index);
    if levels.names.len() < 2 {
        return None;
    }
    let over = match (levels.binned, d.axes.len() > 1) {
        (true, _) => format!(" (mean in {BINS} bins of equal width)"),
        (false, true) => " (mean over the other swept keys)".into(),
        (false, false) => String::new(),
    };
    let title = format!("{what} against {axis}{over}");
    let unit = if field == Field::Gap {
        "gap to OPTI [%]"
    } else {
        "corrected saving [%]"
    };
    let body = match &levels.nums {
        Some(xs) => {
            let mut order: Vec<usize> = (0..xs.len()).collect();
            order.sort_by(|&a, &b| xs[a].total_cmp(&xs[b]));
            Body::Panels {
                x_label: axis_label(axis.rsplit('.').next().unwrap_or(axis)),
                x_range: None,
                panels: vec![Panel {
                    y_label: unit.into(),
                    lines: names
                        .iter()
                        .map(|&n| Line {
                            label: d.name(n).to_string(),
                            points: {
                                let m = means(d, &levels, n, field);
                                order.iter().map(|&i| (xs[i], m[i])).collect()
                            },
                            color: strategy_color(d.name(n)),
                            dashed: false,
                            markers: true,
                        })
                        .collect(),
                    y_range: None,
                }],
            }
        }
        None => Body::Bars {
            y_label: unit.into(),
            series: names
                .iter()
                .map(|&n| (d.name(n).to_string(), strategy_color(d.name(n))))
                .collect(),
            groups: {
                let m: Vec<Vec<f64>> = names.iter().map(|&n| means(d, &levels, n, field)).collect();
                levels
                    .names
                    .iter()
                    .enumerate()
                    .map(|(i, l)| (l.clone(), m.iter().map(|m| m[i]).collect()))
                    .collect()
            },
        },
    };
    Some(Figure {
        name: format!("{stem}_vs_{}", axis.replace('.', "_")),
        title,
        body,
        size: (WIDTH_PX, 100 + PANEL_PX * 2),
    })
}

/// Every figure of a sweep, from its [`Digest`].
pub fn sweep_figures(d: &Digest) -> Vec<Figure> {
    let mut out = Vec::new();
    for a in 0..d.axes.len() {
        out.extend(versus(d, a, Field::Saving, "Fuel saving", "saving"));
        out.extend(versus(d, a, Field::Gap, "RT's gap to OPTI", "rt_gap"));
    }
    let savers = strategies(d, Field::Saving);
    if d.axes.len() == 2 && !savers.is_empty() {
        let (lx, ly) = (levels(d, 0), levels(d, 1));
        let (ax, ay) = (&d.axes[0], &d.axes[1]);
        if lx.nums.is_none() || ly.nums.is_none() {
            return out;
        }
        let (xs, ys) = (lx.names.clone(), ly.names.clone());
        for n in savers {
            let name = d.name(n);
            // The mean in each cell (a factorial's one point; a bin's points).
            let mut sum = vec![vec![0.0; xs.len()]; ys.len()];
            let mut count = vec![vec![0usize; xs.len()]; ys.len()];
            for (r, (x, y)) in d.rows.iter().zip(lx.of_record.iter().zip(&ly.of_record)) {
                if let (Some(x), Some(y), Some(v)) = (x, y, r.get(n, Field::Saving)) {
                    sum[*y][*x] += v;
                    count[*y][*x] += 1;
                }
            }
            let values: Vec<Vec<f64>> = sum
                .iter()
                .zip(&count)
                .map(|(s, c)| {
                    s.iter()
                        .zip(c)
                        .map(|(s, &c)| if c == 0 { f64::NAN } else { s / c as f64 })
                        .collect()
                })
                .collect();
            out.push(Figure {
                name: format!("heatmap_{name}"),
                title: format!(
                    "{name}: corrected fuel saving [%] against its baseline{}",
                    if lx.binned || ly.binned {
                        " (mean in bins of equal width)"
                    } else {
                        ""
                    }
                ),
                body: Body::Heat {
                    x_label: axis_label(ax.rsplit('.').next().unwrap_or(ax)),
                    y_label: axis_label(ay.rsplit('.').next().unwrap_or(ay)),
                    xs: xs.clone(),
                    ys: ys.clone(),
                    values,
                },
                size: (WIDTH_PX, 100 + PANEL_PX * 2),
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use emsopt_io::sweep::PointRecord;

    fn field_of(r: &PointRecord, strategy: &str, field: &str) -> Option<f64> {
        r.strategies
            .iter()
            .find(|s| s.get("name").and_then(|v| v.as_str()) == Some(strategy))
            .and_then(|s| s.get(field))
            .and_then(|v| v.as_f64())
    }

    fn record(i: usize, params: &[(&str, f64)], saving: f64) -> PointRecord {
        PointRecord {
            point_index: i,
            point: format!("p{i}"),
            params: params
                .iter()
                .map(|(k, v)| (k.to_string(), serde_json::json!(v)))
                .collect(),
            strategies: vec![
                serde_json::json!({"name": "BL1", "corrected_saving_pct": 0.0}),
                serde_json::json!({"name": "RT1", "corrected_saving_pct": saving}),
            ],
            error: None,
            fingerprint: None,
        }
    }

    fn line(f: &Figure) -> Vec<(f64, f64)> {
        match &f.body {
            Body::Panels { panels, .. } => panels[0].lines[0].points.clone(),
            _ => panic!("{} is no line figure", f.name),
        }
    }

    #[test]
    fn a_factorial_curve_is_the_mean_over_the_other_key_and_its_heatmap_each_point() {
        let (a, b) = ("battery.capacity_ah", "loads.aux.power_w");
        let mut rs = Vec::new();
        for (i, (x, y)) in [40.0, 70.0, 100.0]
            .iter()
            .flat_map(|x| [600.0, 900.0].map(|y| (*x, y)))
            .enumerate()
        {
            rs.push(record(i, &[(a, x), (b, y)], x / 10.0 + y / 1000.0));
        }
        let axes = [a.to_string(), b.to_string()];
        let figs = sweep_figures(&Digest::of(&axes, &rs));
        let vs_a = figs
            .iter()
            .find(|f| f.name == "saving_vs_battery_capacity_ah")
            .unwrap();
        let want: Vec<(f64, f64)> = [40.0, 70.0, 100.0]
            .iter()
            .map(|x| (*x, ((x / 10.0 + 0.6) + (x / 10.0 + 0.9)) / 2.0))
            .collect();
        assert_eq!(line(vs_a), want);
        let heat = figs.iter().find(|f| f.name == "heatmap_RT1").unwrap();
        let Body::Heat { xs, ys, values, .. } = &heat.body else {
            panic!()
        };
        assert_eq!((xs.len(), ys.len()), (3, 2));
        for r in &rs {
            let (tx, ty) = (r.params[a].to_string(), r.params[b].to_string());
            let x = xs.iter().position(|t| *t == tx).unwrap();
            let y = ys.iter().position(|t| *t == ty).unwrap();
            assert_eq!(
                values[y][x],
                field_of(r, "RT1", "corrected_saving_pct").unwrap()
            );
        }
    }

    #[test]
    fn a_sampled_design_is_drawn_in_bins_whose_means_are_their_points() {
        let a = "battery.capacity_ah";
        let n = 1000;
        let rs: Vec<PointRecord> = (0..n)
            .map(|i| {
                let x = 40.0 + 60.0 * ((i as f64 * 0.618_033_988_749_895).fract());
                record(i, &[(a, x)], x * x / 1000.0)
            })
            .collect();
        let figs = sweep_figures(&Digest::of(&[a.to_string()], &rs));
        let f = figs
            .iter()
            .find(|f| f.name == "saving_vs_battery_capacity_ah")
            .unwrap();
        assert!(f.title.contains("bins"), "{}", f.title);
        let pts = line(f);
        assert_eq!(pts.len(), BINS);
        let (lo, hi) = rs
            .iter()
            .map(|r| r.params[a].as_f64().unwrap())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
                (l.min(x), h.max(x))
            });
        let width = (hi - lo) / BINS as f64;
        for (k, (centre, mean)) in pts.iter().enumerate() {
            assert!((centre - (lo + width * (k as f64 + 0.5))).abs() < 1e-9);
            let inside: Vec<f64> = rs
                .iter()
                .filter(|r| {
                    let x = r.params[a].as_f64().unwrap();
                    (((x - lo) / width) as usize).min(BINS - 1) == k
                })
                .map(|r| field_of(r, "RT1", "corrected_saving_pct").unwrap())
                .collect();
            assert!(!inside.is_empty());
            assert_eq!(*mean, inside.iter().sum::<f64>() / inside.len() as f64);
        }
    }
}
