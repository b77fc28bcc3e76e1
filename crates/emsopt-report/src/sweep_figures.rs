//! Figures of a sweep: fuel saving against each swept key (one curve per strategy, the mean
//! over the other keys), RT's gap to OPTI likewise, and heat maps when two numeric keys are
//! swept.

use crate::figure::{strategy_color, Body, Figure, Line, Panel};
use crate::figures::{axis_label, PANEL_PX, WIDTH_PX};
use emsopt_core::strategy::{Method, Strategy};
use emsopt_io::sweep::PointRecord;

/// `(value text, numeric value)` of an axis in a record.
fn axis_value(r: &PointRecord, axis: &str) -> Option<(String, Option<f64>)> {
    let v = r.params.get(axis)?;
    Some(match v {
        serde_json::Value::String(s) => (s.clone(), None),
        other => (other.to_string(), other.as_f64()),
    })
}

/// Strategies with a saving (every non-baseline), in first-seen order.
fn strategies(records: &[PointRecord], field: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for r in records {
        for s in &r.strategies {
            let (Some(n), true) = (
                s.get("name").and_then(|v| v.as_str()),
                s.get(field).and_then(|v| v.as_f64()).is_some(),
            ) else {
                continue;
            };
            let baseline = Strategy::from_name(n).is_some_and(|s| s.method == Method::Baseline);
            if !baseline && !out.iter().any(|o| o == n) {
                out.push(n.to_string());
            }
        }
    }
    out
}

fn field_of(r: &PointRecord, strategy: &str, field: &str) -> Option<f64> {
    r.strategies
        .iter()
        .find(|s| s.get("name").and_then(|v| v.as_str()) == Some(strategy))
        .and_then(|s| s.get(field))
        .and_then(|v| v.as_f64())
}

/// Distinct values of an axis in sweep order, with their numbers when all are numeric.
fn levels(records: &[PointRecord], axis: &str) -> (Vec<String>, Option<Vec<f64>>) {
    let mut names: Vec<String> = Vec::new();
    let mut nums: Vec<Option<f64>> = Vec::new();
    for r in records {
        if let Some((t, x)) = axis_value(r, axis) {
            if !names.contains(&t) {
                names.push(t);
                nums.push(x);
            }
        }
    }
    let all: Option<Vec<f64>> = nums.into_iter().collect();
    (names, all)
}

/// Mean of `field` of `strategy` over the records whose `axis` is `level`.
fn mean_at(records: &[PointRecord], axis: &str, level: &str, strategy: &str, field: &str) -> f64 {
    let v: Vec<f64> = records
        .iter()
        .filter(|r| axis_value(r, axis).is_some_and(|(t, _)| t == level))
        .filter_map(|r| field_of(r, strategy, field))
        .collect();
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

fn versus(
    records: &[PointRecord],
    axes: &[String],
    axis: &str,
    field: &str,
    what: &str,
    stem: &str,
) -> Option<Figure> {
    let names = strategies(records, field);
    let (levels, nums) = levels(records, axis);
    if names.is_empty() || levels.len() < 2 {
        return None;
    }
    let over = if axes.len() > 1 {
        " (mean over the other swept keys)"
    } else {
        ""
    };
    let title = format!("{what} against {axis}{over}");
    let unit = if field == "gap_to_opti_pct" {
        "gap to OPTI [%]"
    } else {
        "corrected saving [%]"
    };
    let body = match nums {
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
                        .map(|n| Line {
                            label: n.clone(),
                            points: order
                                .iter()
                                .map(|&i| (xs[i], mean_at(records, axis, &levels[i], n, field)))
                                .collect(),
                            color: strategy_color(n),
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
                .map(|n| (n.clone(), strategy_color(n)))
                .collect(),
            groups: levels
                .iter()
                .map(|l| {
                    (
                        l.clone(),
                        names
                            .iter()
                            .map(|n| mean_at(records, axis, l, n, field))
                            .collect(),
                    )
                })
                .collect(),
        },
    };
    Some(Figure {
        name: format!("{stem}_vs_{}", axis.replace('.', "_")),
        title,
        body,
        size: (WIDTH_PX, 100 + PANEL_PX * 2),
    })
}

/// Every figure of a sweep.
pub fn sweep_figures(axes: &[String], records: &[PointRecord]) -> Vec<Figure> {
    let mut out = Vec::new();
    for a in axes {
        out.extend(versus(
            records,
            axes,
            a,
            "corrected_saving_pct",
            "Fuel saving",
            "saving",
        ));
        out.extend(versus(
            records,
            axes,
            a,
            "gap_to_opti_pct",
            "RT's gap to OPTI",
            "rt_gap",
        ));
    }
    let numeric: Vec<&String> = axes
        .iter()
        .filter(|a| levels(records, a).1.is_some())
        .collect();
    if axes.len() == 2 && numeric.len() == 2 {
        let (ax, ay) = (numeric[0], numeric[1]);
        let (xs, _) = levels(records, ax);
        let (ys, _) = levels(records, ay);
        for n in strategies(records, "corrected_saving_pct") {
            let values = ys
                .iter()
                .map(|y| {
                    xs.iter()
                        .map(|x| {
                            records
                                .iter()
                                .find(|r| {
                                    axis_value(r, ax).is_some_and(|(t, _)| &t == x)
                                        && axis_value(r, ay).is_some_and(|(t, _)| &t == y)
                                })
                                .and_then(|r| field_of(r, &n, "corrected_saving_pct"))
                                .unwrap_or(f64::NAN)
                        })
                        .collect()
                })
                .collect();
            out.push(Figure {
                name: format!("heatmap_{n}"),
                title: format!("{n}: corrected fuel saving [%] against its baseline"),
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
