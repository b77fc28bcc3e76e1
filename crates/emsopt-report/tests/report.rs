//! The report of a scenario renders, its files are valid SVG, PNG and HTML, and each plot
//! shows exactly the data of its time series.

use emsopt_io::output::{write_all, Summary};
use emsopt_io::scenario::Scenario;
use emsopt_report::columns::Columns;
use emsopt_report::figure::{Body, PNG_SCALE};
use emsopt_report::figures::{paper_figures, FuelBar, RunSeries};
use std::path::Path;

/// The default scenario with the fast strategies of both cases (OPTI2 is slow in debug).
fn scenario() -> Scenario {
    let mut s = Scenario::default();
    s.strategies.run = ["BL1", "OPTI1", "RT1", "BL2", "RT2"]
        .map(|n| n.parse().unwrap())
        .to_vec();
    s
}

/// Runs [`scenario`] and writes its summary and time series into `dir`.
fn run_into(
    dir: &Path,
) -> (
    Scenario,
    emsopt_io::scenario::Setup,
    Summary,
    Vec<emsopt_io::output::TimeSeriesFile>,
) {
    let sc = scenario();
    let setup = sc.build("test", Path::new(".")).unwrap();
    let study = emsopt_io::study::run(&setup).unwrap();
    let summary = Summary::new(&setup, &study);
    let series = write_all(dir, &setup, &study, &summary).unwrap();
    (sc, setup, summary, series)
}

/// The points of every 2-px curve in an SVG (plotters writes one `<polyline>` per curve).
fn curves(svg: &str) -> Vec<Vec<(f64, f64)>> {
    svg.split("<polyline")
        .skip(1)
        .filter(|p| p.contains("stroke-width=\"2\""))
        .filter_map(|p| {
            let pts = p.split("points=\"").nth(1)?.split('"').next()?;
            Some(
                pts.split_whitespace()
                    .filter_map(|xy| {
                        let (x, y) = xy.split_once(',')?;
                        Some((x.parse().ok()?, y.parse().ok()?))
                    })
                    .collect(),
            )
        })
        .filter(|c: &Vec<(f64, f64)>| c.len() > 2)
        .collect()
}

#[test]
fn the_default_report_renders_into_valid_files() {
    let d = tempfile::tempdir().unwrap();
    let (sc, _, summary, series) = run_into(d.path());
    let written =
        emsopt_report::write_report(d.path(), &summary, &sc.to_toml(), &series, None).unwrap();
    for stem in [
        "speed_gear",
        "alternator_torque_case1",
        "alternator_torque_case2",
        "alternator_torque_zoom",
        "soc",
        "costate",
        "voltages",
        "dcdc_current",
        "fuel",
    ] {
        let svg = std::fs::read_to_string(d.path().join(format!("{stem}.svg"))).unwrap();
        // Valid SVG: a full SVG parser reads it.
        let tree = resvg::usvg::Tree::from_str(&svg, &resvg::usvg::Options::default())
            .unwrap_or_else(|e| panic!("{stem}.svg: {e}"));
        assert!(tree.size().width() >= 1000.0, "{stem}.svg too small");
        // Valid PNG of twice the SVG's size.
        let png = std::fs::File::open(d.path().join(format!("{stem}.png"))).unwrap();
        let mut reader = png::Decoder::new(std::io::BufReader::new(png))
            .read_info()
            .unwrap_or_else(|e| panic!("{stem}.png: {e}"));
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(info.width as f32, tree.size().width() * PNG_SCALE as f32);
        // Not blank: some pixels are dark (text, axes).
        assert!(
            buf.chunks(3).filter(|p| p[0] < 80).count() > 1000,
            "{stem}.png blank"
        );
    }
    assert_eq!(written.len(), 9 * 2 + 1);
    let html = std::fs::read_to_string(d.path().join("report.html")).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>") && html.trim_end().ends_with("</html>"));
    for tag in ["table", "tr", "figure", "svg", "ul", "pre", "h2"] {
        let open =
            html.matches(&format!("<{tag}>")).count() + html.matches(&format!("<{tag} ")).count();
        assert_eq!(
            open,
            html.matches(&format!("</{tag}>")).count(),
            "<{tag}> unbalanced"
        );
    }
    assert_eq!(html.matches("<figure").count(), 9);
    assert!(html.contains("Table 1") && html.contains("Table 2"));
    assert!(html.contains("ASSUMED") && html.contains("public data"));
    assert!(html.contains("font/ttf;base64,"), "the font is embedded");
    // Self-contained: nothing is fetched.
    for bad in ["src=\"http", "href=\"http", "url(http", "<script src"] {
        assert!(!html.contains(bad), "report.html loads {bad}");
    }
    for r in &summary.strategies {
        assert!(
            html.contains(&format!("{:.3}", r.fuel_g)),
            "{} fuel",
            r.strategy
        );
    }
}

#[test]
fn a_plot_shows_exactly_its_time_series() {
    let d = tempfile::tempdir().unwrap();
    let (_, setup, summary, series) = run_into(d.path());
    // The figures are made from the files as written.
    let runs: Vec<RunSeries> = series
        .iter()
        .map(|f| RunSeries {
            strategy: f.strategy,
            columns: Columns::read(&f.path).unwrap(),
        })
        .collect();
    let fuel: Vec<FuelBar> = summary
        .strategies
        .iter()
        .map(|s| FuelBar {
            name: s.strategy.name().into(),
            fuel_g: s.fuel_g,
            fuel_corrected_g: s.fuel_corrected_g,
        })
        .collect();
    let window = (200.0, 320.0);
    let figs = paper_figures(&runs, &fuel, "artemis_rural_road", Some(window)).unwrap();
    let n = runs[0].columns.len();
    assert_eq!(n, setup.drive.len());
    let soc = figs.iter().find(|f| f.name == "soc").unwrap();
    let Body::Panels { panels, .. } = &soc.body else {
        panic!()
    };
    for (i, p) in panels.iter().enumerate() {
        let (lo, hi) = soc.y_span(i).unwrap();
        let (mut lo_data, mut hi_data) = (f64::INFINITY, f64::NEG_INFINITY);
        for l in &p.lines {
            let r = runs.iter().find(|r| r.strategy.name() == l.label).unwrap();
            let col = r.columns.get("soc_pct").unwrap();
            let ys: Vec<f64> = l.points.iter().map(|q| q.1).collect();
            assert_eq!(ys, col, "{} SOC", l.label);
            let (a, b) = (
                col.iter().copied().fold(f64::INFINITY, f64::min),
                col.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            );
            lo_data = lo_data.min(a);
            hi_data = hi_data.max(b);
        }
        // The axis is the panel's data range padded by 5 % on each side.
        let pad = 0.05 * (hi_data - lo_data);
        assert!((lo - (lo_data - pad)).abs() < 1e-9 && (hi - (hi_data + pad)).abs() < 1e-9);
    }
    // Every curve drawn has one vertex per sample: 5 strategies in the SOC figure.
    let svg = soc.to_svg().unwrap();
    let drawn = curves(&svg);
    assert_eq!(drawn.len(), 5);
    assert!(drawn.iter().all(|c| c.len() == n), "vertices per curve");
    // The zoom window draws just the samples inside it, and spans the plot's width.
    let zoom = figs
        .iter()
        .find(|f| f.name == "alternator_torque_zoom")
        .unwrap();
    let t = runs[0].columns.get("time_s").unwrap();
    let inside = t
        .iter()
        .filter(|&&x| x >= window.0 && x <= window.1)
        .count();
    let drawn = curves(&zoom.to_svg().unwrap());
    assert_eq!(drawn.len(), 5);
    for c in &drawn {
        assert_eq!(c.len(), inside);
        let xs: Vec<f64> = c.iter().map(|p| p.0).collect();
        let w = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - xs.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(w > 900.0, "zoomed curve spans {w} px");
    }
}

#[test]
fn quick_plot_reads_files_and_names_missing_columns() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("timeseries_RT1.csv");
    std::fs::write(
        &p,
        "time_s,soc_pct,clutch\n0,80,closed\n1,80.5,closed\n2,80.2,open\n",
    )
    .unwrap();
    let c = Columns::read(&p).unwrap();
    let f =
        emsopt_report::figures::quick_plot(std::slice::from_ref(&c), "time_s", &["soc_pct".into()])
            .unwrap();
    let svg = f.to_svg().unwrap();
    assert!(svg.contains("soc [%]") && svg.contains("time [s]"));
    let drawn = curves(&svg);
    assert_eq!(drawn.len(), 1);
    assert_eq!(drawn[0].len(), 3);
    let e = emsopt_report::figures::quick_plot(&[c], "time_s", &["speed_kmh".into()])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("timeseries_RT1.csv") && e.contains("speed_kmh") && e.contains("soc_pct"),
        "{e}"
    );
}
