//! emsopt's figures and report, made from the time-series CSV that `emsopt run --out` writes
//! (so a plot shows exactly what its file holds).
//!
//! - [`columns`]: a time-series CSV read into named numeric columns.
//! - [`figure`]: a figure as data (panels of lines, or bars) and its SVG and PNG renderings.
//! - [`figures`]: the paper's figures 12–18 from a run's time series.
//! - [`report`]: the self-contained `report.html`;
//! - [`sweep_figures`]: saving and RT's gap against swept keys, heat maps.
//! - [`font`]: the bundled DejaVu Sans subset every figure is drawn with.

pub mod columns;
pub mod error;
pub mod figure;
pub mod figures;
pub mod font;
pub mod report;
pub mod sweep_figures;

pub use error::{Error, Result};

use emsopt_io::output::{write_atomic, Summary, TimeSeriesFile};
use std::path::{Path, PathBuf};

/// Writes what `emsopt run --out DIR` writes into the folder `staged` was begun on
/// ([`emsopt_io::output::RunOutput::begin`]): `summary.json`, one time series per strategy
/// and, with `report`, the figures and `report.html`. The files are staged and moved in
/// together; on an error none is left. Returns the names written.
pub fn write_run(
    staged: emsopt_io::output::RunOutput,
    run: &emsopt_io::runner::Finished,
    report: bool,
    zoom: Option<(f64, f64)>,
) -> Result<Vec<String>> {
    if run.study.results.is_empty() {
        return Err(Error::NoResult {
            dir: staged.dir().display().to_string(),
        });
    }
    if let Some(window) = zoom {
        check_zoom(&run.setup.cycle, window)?;
    }
    let series = emsopt_io::output::write_all(staged.path(), &run.setup, &run.study, &run.summary)?;
    if report {
        let toml = run.setup.scenario.to_toml();
        write_report(staged.path(), &run.summary, &toml, &series, zoom)?;
    }
    Ok(staged.commit()?)
}

/// A zoom window `(start, end)`, s, that shows part of `cycle`: an error when it lies wholly
/// outside the cycle's time span (its figure would be blank).
pub fn check_zoom(cycle: &emsopt_core::cycle::Cycle, (start, end): (f64, f64)) -> Result<()> {
    if cycle.shows(start, end) {
        return Ok(());
    }
    let (t0, t1) = cycle.span();
    Err(Error::Zoom { start, end, t0, t1 })
}

/// Writes every figure as `NAME.svg` and `NAME.png` and `report.html` into `dir`, from the
/// time series just written; `zoom`: the alternator-torque window, s. Returns the files
/// written.
pub fn write_report(
    dir: &Path,
    summary: &Summary,
    scenario_toml: &str,
    series: &[TimeSeriesFile],
    zoom: Option<(f64, f64)>,
) -> Result<Vec<PathBuf>> {
    let runs = series
        .iter()
        .map(|f| {
            Ok(figures::RunSeries {
                strategy: f.strategy,
                columns: columns::Columns::parse(&f.path.display().to_string(), &f.csv)?,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let fuel: Vec<figures::FuelBar> = summary
        .strategies
        .iter()
        .map(|s| figures::FuelBar {
            name: s.strategy.name().into(),
            fuel_g: s.fuel_g,
            fuel_corrected_g: s.fuel_corrected_g,
        })
        .collect();
    let mut written = Vec::new();
    let mut rendered = Vec::new();
    for f in figures::paper_figures(&runs, &fuel, &summary.cycle, zoom)? {
        let svg = write_figure(dir, &f, &mut written)?;
        rendered.push((f, svg));
    }
    let p = dir.join("report.html");
    write_atomic(
        &p,
        report::report_html(summary, scenario_toml, &rendered)?.as_bytes(),
    )?;
    written.push(p);
    Ok(written)
}

/// Writes the figures of a sweep (SVG and PNG) of its digest into `dir`; returns the files
/// written.
pub fn write_sweep_figures(dir: &Path, digest: &emsopt_io::sweep::Digest) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    for f in sweep_figures::sweep_figures(digest) {
        write_figure(dir, &f, &mut written)?;
    }
    Ok(written)
}

/// Writes `NAME.svg` and `NAME.png` of a figure atomically, adds them to `written`, and
/// returns the SVG text.
fn write_figure(dir: &Path, f: &figure::Figure, written: &mut Vec<PathBuf>) -> Result<String> {
    let svg = f.to_svg()?;
    let png = f.to_png()?;
    for (ext, bytes) in [("svg", svg.as_bytes()), ("png", png.as_slice())] {
        let p = dir.join(format!("{}.{ext}", f.name));
        write_atomic(&p, bytes)?;
        written.push(p);
    }
    Ok(svg)
}
