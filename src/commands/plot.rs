//! `emsopt plot`: columns of time-series CSVs as a figure.

use crate::cli::PlotArgs;
use anyhow::Result;

/// `emsopt plot`.
pub(crate) fn plot(args: PlotArgs) -> Result<()> {
    let PlotArgs { files, y, x, out } = args;
    let cols = files
        .iter()
        .map(|f| emsopt_report::columns::Columns::read(f))
        .collect::<Result<Vec<_>, _>>()?;
    let fig = emsopt_report::figures::quick_plot(&cols, &x, &y)?;
    let out = out.unwrap_or_else(|| {
        let stem = files[0]
            .file_stem()
            .map_or("plot".into(), |s| s.to_string_lossy().into_owned());
        files[0].with_file_name(format!("{stem}_{}.svg", y.join("_")))
    });
    let bytes = match out.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("svg") => fig.to_svg()?.into_bytes(),
        Some(e) if e.eq_ignore_ascii_case("png") => fig.to_png()?,
        _ => anyhow::bail!(
            "--out {}: the file name must end in .svg or .png",
            out.display()
        ),
    };
    emsopt_io::output::write_atomic(&out, &bytes)?;
    println!("{}", out.display());
    Ok(())
}
