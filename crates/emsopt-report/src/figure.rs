//! A figure as plain data, and its renderings: SVG text (inline in the report) and PNG
//! bytes (for slides), both drawn by the same code with the bundled font.

use crate::error::{Error, Result};
use crate::font::{self, FAMILY};
use plotters::coord::Shift;
use plotters::prelude::*;

/// An RGB colour.
pub type Rgb = (u8, u8, u8);

/// One curve.
#[derive(Clone, Debug, PartialEq)]
pub struct Line {
    /// Legend text (empty: no legend entry).
    pub label: String,
    /// `(x, y)`; non-finite points break the curve.
    pub points: Vec<(f64, f64)>,
    /// Colour.
    pub color: Rgb,
    /// Drawn dashed (a reference, a constant).
    pub dashed: bool,
    /// A dot at every point (sparse data, as in sweeps).
    pub markers: bool,
}

/// One plot area of a figure, sharing the figure's x axis.
#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    /// Y axis label with its unit.
    pub y_label: String,
    /// The curves.
    pub lines: Vec<Line>,
    /// Fixed y range, else the data's (padded).
    pub y_range: Option<(f64, f64)>,
}

/// What a figure shows.
#[derive(Clone, Debug, PartialEq)]
pub enum Body {
    /// Panels stacked vertically over one x axis.
    Panels {
        /// X axis label with its unit.
        x_label: String,
        /// The x window shown, else the data's span.
        x_range: Option<(f64, f64)>,
        /// Top to bottom.
        panels: Vec<Panel>,
    },
    /// A heat map: one coloured, labelled cell per (x, y) pair.
    Heat {
        /// X axis label with its unit.
        x_label: String,
        /// Y axis label with its unit.
        y_label: String,
        /// Column labels, left to right.
        xs: Vec<String>,
        /// Row labels, bottom to top.
        ys: Vec<String>,
        /// `values[row][column]`; NaN: no value.
        values: Vec<Vec<f64>>,
    },
    /// Grouped bars: one group per category, one bar per series.
    Bars {
        /// Y axis label with its unit.
        y_label: String,
        /// Series names and colours.
        series: Vec<(String, Rgb)>,
        /// `(category, one value per series)`.
        groups: Vec<(String, Vec<f64>)>,
    },
}

/// A figure.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// File stem (`soc` gives `soc.svg`, `soc.png`).
    pub name: String,
    /// Title drawn at the top.
    pub title: String,
    /// Content.
    pub body: Body,
    /// Width and height, px.
    pub size: (u32, u32),
}

/// Strategy colours, the same in every figure.
pub fn strategy_color(name: &str) -> Rgb {
    use emsopt_core::strategy::{Method, Strategy};
    match Strategy::from_name(name).map(|s| s.method) {
        Some(Method::Baseline) => (90, 90, 90),
        Some(Method::Optimal) => (31, 119, 180),
        Some(Method::LambdaControl) => (230, 110, 0),
        Some(Method::DynamicProgramming) => (44, 160, 44),
        None => (148, 103, 189),
    }
}

/// A palette for curves that are not strategies.
pub const PALETTE: [Rgb; 6] = [
    (31, 119, 180),
    (230, 110, 0),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (90, 90, 90),
];

/// PNG pixels per SVG pixel (crisp on high-density screens and slides).
pub const PNG_SCALE: u32 = 2;

const TITLE_PX: u32 = 26;
/// Room right of a panel for its legend, px.
const LEGEND_PX: u32 = 150;
const LABEL_PX: u32 = 19;
const TICK_PX: u32 = 16;

impl Figure {
    /// The figure as an SVG document.
    pub fn to_svg(&self) -> Result<String> {
        let mut s = String::new();
        {
            let root = SVGBackend::with_string(&mut s, self.size).into_drawing_area();
            self.draw(&root)?;
            root.present().map_err(|e| self.err(e))?;
        }
        Ok(s)
    }

    /// The figure as PNG bytes: its SVG rasterised (by resvg, with the bundled font) at
    /// [`PNG_SCALE`] times its size, so the PNG shows exactly what the SVG does.
    pub fn to_png(&self) -> Result<Vec<u8>> {
        let svg = self.to_svg()?;
        let tree =
            resvg::usvg::Tree::from_str(&svg, font::usvg_options()).map_err(|e| self.err(e))?;
        let (w, h) = (self.size.0 * PNG_SCALE, self.size.1 * PNG_SCALE);
        let mut pixmap = resvg::tiny_skia::Pixmap::new(w, h)
            .ok_or_else(|| self.err(format!("cannot make a {w} × {h} px image")))?;
        let k = PNG_SCALE as f32;
        resvg::render(
            &tree,
            resvg::tiny_skia::Transform::from_scale(k, k),
            &mut pixmap.as_mut(),
        );
        // Opaque white background: RGB, 3 bytes a pixel, best compression.
        let rgb: Vec<u8> = pixmap
            .pixels()
            .iter()
            .flat_map(|p| {
                let c = p.demultiply();
                [c.red(), c.green(), c.blue()]
            })
            .collect();
        let mut out = Vec::new();
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Default);
        enc.set_filter(png::FilterType::Paeth);
        let mut writer = enc.write_header().map_err(|e| self.err(e))?;
        writer.write_image_data(&rgb).map_err(|e| self.err(e))?;
        writer.finish().map_err(|e| self.err(e))?;
        Ok(out)
    }

    fn err(&self, e: impl std::fmt::Display) -> Error {
        Error::Draw {
            figure: self.name.clone(),
            message: e.to_string(),
        }
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        font::register();
        root.fill(&WHITE).map_err(|e| self.err(e))?;
        let area = root
            .titled(&self.title, (FAMILY, TITLE_PX))
            .map_err(|e| self.err(e))?;
        match &self.body {
            Body::Panels {
                x_label,
                x_range,
                panels,
            } => self.draw_panels(&area, x_label, *x_range, panels),
            Body::Bars {
                y_label,
                series,
                groups,
            } => self.draw_bars(&area, y_label, series, groups),
            Body::Heat {
                x_label,
                y_label,
                xs,
                ys,
                values,
            } => self.draw_heat(&area, x_label, y_label, xs, ys, values),
        }
    }

    /// The x span shown: the window asked for, else the data's.
    pub fn x_span(&self) -> Option<(f64, f64)> {
        let Body::Panels {
            x_range, panels, ..
        } = &self.body
        else {
            return None;
        };
        if x_range.is_some() {
            return *x_range;
        }
        span(
            panels
                .iter()
                .flat_map(|p| &p.lines)
                .flat_map(|l| l.points.iter().map(|p| p.0)),
        )
    }

    /// The y span of panel `i` (padded), given the x span shown.
    pub fn y_span(&self, i: usize) -> Option<(f64, f64)> {
        let Body::Panels { panels, .. } = &self.body else {
            return None;
        };
        let p = panels.get(i)?;
        if p.y_range.is_some() {
            return p.y_range;
        }
        let (x0, x1) = self.x_span()?;
        let (lo, hi) = span(
            p.lines
                .iter()
                .flat_map(|l| &l.points)
                .filter(|q| q.0 >= x0 && q.0 <= x1)
                .map(|q| q.1),
        )?;
        let pad = if hi > lo {
            0.05 * (hi - lo)
        } else {
            0.05 * lo.abs().max(1.0)
        };
        Some((lo - pad, hi + pad))
    }

    fn draw_panels<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        x_label: &str,
        _x_range: Option<(f64, f64)>,
        panels: &[Panel],
    ) -> Result<()> {
        let (x0, x1) = self
            .x_span()
            .ok_or_else(|| Error::Empty(self.name.clone()))?;
        let areas = area.split_evenly((panels.len().max(1), 1));
        for (i, (p, a)) in panels.iter().zip(&areas).enumerate() {
            let Some((y0, y1)) = self.y_span(i) else {
                continue;
            };
            let last = i + 1 == panels.len();
            let mut chart = ChartBuilder::on(a)
                .margin_left(10)
                .margin_right(LEGEND_PX)
                .margin_top(8)
                .x_label_area_size(if last { 52 } else { 28 })
                .y_label_area_size(88)
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(|e| self.err(e))?;
            let mut mesh = chart.configure_mesh();
            mesh.y_desc(p.y_label.as_str())
                .label_style((FAMILY, TICK_PX))
                .axis_desc_style((FAMILY, LABEL_PX))
                .light_line_style(RGBColor(246, 246, 246))
                .bold_line_style(RGBColor(222, 222, 222))
                .x_labels(10)
                .y_labels(6)
                .x_label_formatter(&tick)
                .y_label_formatter(&tick);
            if last {
                mesh.x_desc(x_label);
            }
            mesh.draw().map_err(|e| self.err(e))?;
            let mut legend = Vec::new();
            for l in &p.lines {
                let color = RGBColor(l.color.0, l.color.1, l.color.2);
                let style = ShapeStyle {
                    color: color.to_rgba(),
                    filled: false,
                    stroke_width: 2,
                };
                for seg in segments(&l.points, x0, x1) {
                    if l.dashed {
                        chart
                            .draw_series(DashedLineSeries::new(seg, 8, 5, style))
                            .map_err(|e| self.err(e))?;
                    } else {
                        chart
                            .draw_series(LineSeries::new(seg, style))
                            .map_err(|e| self.err(e))?;
                    }
                }
                if l.markers {
                    let dots = l
                        .points
                        .iter()
                        .filter(|q| q.0.is_finite() && q.1.is_finite() && q.0 >= x0 && q.0 <= x1)
                        .map(|&q| Circle::new(q, 4, color.filled()));
                    chart.draw_series(dots).map_err(|e| self.err(e))?;
                }
                if !l.label.is_empty() {
                    legend.push((l.label.as_str(), style));
                }
            }
            // The legend sits right of the plot, where it hides no data.
            let (xs, ys) = chart.plotting_area().get_pixel_range();
            let base = a.get_base_pixel();
            let (lx, ly) = (xs.end - base.0 + 14, ys.start - base.1 + 4);
            for (j, (label, style)) in legend.into_iter().enumerate() {
                let y = ly + 10 + 24 * j as i32;
                a.draw(&PathElement::new(vec![(lx, y), (lx + 26, y)], style))
                    .map_err(|e| self.err(e))?;
                a.draw(&Text::new(
                    label.to_string(),
                    (lx + 34, y - 9),
                    (FAMILY, TICK_PX),
                ))
                .map_err(|e| self.err(e))?;
            }
        }
        Ok(())
    }

    fn draw_heat<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        x_label: &str,
        y_label: &str,
        xs: &[String],
        ys: &[String],
        values: &[Vec<f64>],
    ) -> Result<()> {
        let (lo, hi) = span(values.iter().flatten().copied())
            .ok_or_else(|| Error::Empty(self.name.clone()))?;
        let (nx, ny) = (xs.len(), ys.len());
        let mut chart = ChartBuilder::on(area)
            .margin(15)
            .x_label_area_size(55)
            .y_label_area_size(100)
            .build_cartesian_2d(0.0..nx as f64, 0.0..ny as f64)
            .map_err(|e| self.err(e))?;
        let label = |names: &[String], v: f64| {
            let i = (v - 0.5).round();
            if (v - 0.5 - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < names.len() {
                names[i as usize].clone()
            } else {
                String::new()
            }
        };
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .label_style((FAMILY, TICK_PX))
            .axis_desc_style((FAMILY, LABEL_PX))
            .x_labels(2 * nx + 1)
            .y_labels(2 * ny + 1)
            .x_label_formatter(&|v| label(xs, *v))
            .y_label_formatter(&|v| label(ys, *v))
            .draw()
            .map_err(|e| self.err(e))?;
        for (r, row) in values.iter().enumerate() {
            for (c, &v) in row.iter().enumerate() {
                if !v.is_finite() {
                    continue;
                }
                let t = if hi > lo { (v - lo) / (hi - lo) } else { 0.5 };
                let (cr, cg, cb) = viridis(t);
                let (x, y) = (c as f64, r as f64);
                chart
                    .draw_series([Rectangle::new(
                        [(x + 0.02, y + 0.02), (x + 0.98, y + 0.98)],
                        RGBColor(cr, cg, cb).filled(),
                    )])
                    .map_err(|e| self.err(e))?;
                let ink = if t > 0.6 { BLACK } else { WHITE };
                chart
                    .draw_series([Text::new(
                        format!("{v:.2}"),
                        (x + 0.38, y + 0.55),
                        TextStyle::from((FAMILY, TICK_PX)).color(&ink),
                    )])
                    .map_err(|e| self.err(e))?;
            }
        }
        Ok(())
    }

    fn draw_bars<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        y_label: &str,
        series: &[(String, Rgb)],
        groups: &[(String, Vec<f64>)],
    ) -> Result<()> {
        let Some((lo, top)) = span(groups.iter().flat_map(|g| g.1.iter().copied())) else {
            return Err(Error::Empty(self.name.clone()));
        };
        let floor = bar_floor(lo, top);
        let room = top - floor;
        let n = groups.len();
        let ns = series.len().max(1) as f64;
        let mut chart = ChartBuilder::on(area)
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(88)
            .build_cartesian_2d(0.0..n as f64, floor..top + 0.18 * room)
            .map_err(|e| self.err(e))?;
        let names: Vec<String> = groups.iter().map(|g| g.0.clone()).collect();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .y_desc(y_label)
            .y_label_formatter(&tick)
            .label_style((FAMILY, TICK_PX))
            .axis_desc_style((FAMILY, LABEL_PX))
            .light_line_style(RGBColor(235, 235, 235))
            .bold_line_style(RGBColor(215, 215, 215))
            .x_labels(n * 2 + 1)
            .x_label_formatter(&|x: &f64| {
                let i = (x - 0.5).round();
                if (x - 0.5 - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < names.len() {
                    names[i as usize].clone()
                } else {
                    String::new()
                }
            })
            .draw()
            .map_err(|e| self.err(e))?;
        let width = 0.8 / ns;
        for (j, (label, c)) in series.iter().enumerate() {
            let color = RGBColor(c.0, c.1, c.2);
            let bars = groups.iter().enumerate().filter_map(|(i, g)| {
                let v = *g.1.get(j)?;
                v.is_finite().then(|| {
                    let x = i as f64 + 0.1 + j as f64 * width;
                    Rectangle::new([(x, floor), (x + width * 0.95, v)], color.filled())
                })
            });
            chart
                .draw_series(bars)
                .map_err(|e| self.err(e))?
                .label(label.as_str())
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 6), (x + 16, y + 6)], color.filled())
                });
            let texts = groups.iter().enumerate().filter_map(|(i, g)| {
                let v = *g.1.get(j)?;
                v.is_finite().then(|| {
                    let x = i as f64 + 0.1 + (j as f64 + 0.12) * width;
                    Text::new(
                        format!("{v:.1}"),
                        (x, v + 0.07 * room),
                        (FAMILY, TICK_PX - 2),
                    )
                })
            });
            chart.draw_series(texts).map_err(|e| self.err(e))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .label_font((FAMILY, TICK_PX))
            .draw()
            .map_err(|e| self.err(e))?;
        Ok(())
    }
}

/// A colour for `t` in [0, 1]: viridis, sampled at five anchors.
pub fn viridis(t: f64) -> Rgb {
    const A: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    } * 4.0;
    let i = (t.floor() as usize).min(3);
    let f = t - i as f64;
    let mix = |a: f64, b: f64| (a + (b - a) * f).round() as u8;
    (
        mix(A[i].0, A[i + 1].0),
        mix(A[i].1, A[i + 1].1),
        mix(A[i].2, A[i + 1].2),
    )
}

/// A tick label: as few decimals as the value needs (at most 3).
fn tick(v: &f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// Where the value axis of a bar chart starts: zero when the bars differ by much of their
/// height, else a round number below the smallest (the title says so).
pub fn bar_floor(lo: f64, hi: f64) -> f64 {
    if lo <= 0.0 || hi - lo > 0.3 * hi {
        return 0.0;
    }
    let step = 10f64.powf((hi - lo).max(1e-9).log10().floor());
    ((lo - (hi - lo)) / step).floor().max(0.0) * step
}

/// Min and max of the finite values.
fn span(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if lo < hi {
        Some((lo, hi))
    } else if lo == hi {
        Some((lo - 0.5, hi + 0.5))
    } else {
        None
    }
}

/// Runs of finite points inside `[x0, x1]`.
fn segments(points: &[(f64, f64)], x0: f64, x1: f64) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for &(x, y) in points {
        if x.is_finite() && y.is_finite() && x >= x0 && x <= x1 {
            cur.push((x, y));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fig() -> Figure {
        Figure {
            name: "t".into(),
            title: "Test".into(),
            body: Body::Panels {
                x_label: "time [s]".into(),
                x_range: None,
                panels: vec![Panel {
                    y_label: "y [V]".into(),
                    lines: vec![Line {
                        label: "a".into(),
                        points: vec![(0.0, 1.0), (1.0, f64::NAN), (2.0, 3.0), (3.0, 2.0)],
                        color: PALETTE[0],
                        dashed: false,
                        markers: false,
                    }],
                    y_range: None,
                }],
            },
            size: (600, 300),
        }
    }

    #[test]
    fn nan_breaks_a_curve_and_spans_ignore_it() {
        assert_eq!(
            segments(&fig_points(), 0.0, 3.0),
            vec![vec![(0.0, 1.0)], vec![(2.0, 3.0), (3.0, 2.0)]]
        );
        let f = fig();
        assert_eq!(f.x_span(), Some((0.0, 3.0)));
        let (lo, hi) = f.y_span(0).unwrap();
        assert!((lo - 0.9).abs() < 1e-12 && (hi - 3.1).abs() < 1e-12);
    }

    fn fig_points() -> Vec<(f64, f64)> {
        vec![(0.0, 1.0), (1.0, f64::NAN), (2.0, 3.0), (3.0, 2.0)]
    }

    #[test]
    fn renders_svg_and_png() {
        let f = fig();
        let svg = f.to_svg().unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("y [V]") && svg.contains("time [s]"));
        let png = f.to_png().unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    }

    #[test]
    fn nothing_to_draw_is_an_error() {
        let mut f = fig();
        if let Body::Panels { panels, .. } = &mut f.body {
            panels[0].lines[0].points = vec![(f64::NAN, 1.0)];
        }
        assert!(matches!(f.to_svg(), Err(Error::Empty(_))));
    }
}
