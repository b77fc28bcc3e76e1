//! `emsopt run`: a scenario's strategies, the summary, the outputs.

use crate::cli::RunArgs;
use crate::commands::load;
use crate::progress::Bars;
use anyhow::Result;
use emsopt_io::runner::RunOptions;

/// `emsopt run`.
pub(crate) fn run(args: RunArgs, bars: &Bars) -> Result<()> {
    let RunArgs {
        scenario,
        out,
        json,
        with_dp,
        dp_convergence,
        zoom,
        no_report,
    } = args;
    // Created (with parents) and checked before any work; the run's files are staged
    // inside and moved in together at the end.
    let staged = out
        .as_deref()
        .map(emsopt_io::output::RunOutput::begin)
        .transpose()?;
    let (sc, label, base) = load(scenario.as_deref())?;
    let options = RunOptions {
        with_dp,
        dp_convergence,
        history: out.is_some(),
        zoom_s: zoom,
    };
    let done = emsopt_io::runner::run_scenario(sc, &label, &base, options, bars)?;
    for note in &done.notes {
        eprintln!("note: {note}");
    }
    let (summary, study) = (&done.summary, &done.study);
    // A run with no result writes nothing: an earlier run's outputs in the folder stay.
    let written = match staged.map(|s| emsopt_report::write_run(s, &done, !no_report, zoom)) {
        Some(Ok(_)) => true,
        Some(Err(emsopt_report::Error::NoResult { .. })) | None => false,
        Some(Err(e)) => return Err(e.into()),
    };
    if json {
        println!("{}", summary.to_json());
    } else {
        print!("{}", summary.to_table());
        if let (Some(dir), true) = (&out, written) {
            println!("Results written to {}", dir.display());
        }
    }
    if study.results.is_empty() {
        let names: Vec<&str> = study.failures.iter().map(|f| f.strategy.name()).collect();
        anyhow::bail!(
            "every strategy failed ({}); their errors are above{}",
            names.join(", "),
            match &out {
                Some(dir) => format!(
                    ". Nothing was written: {} keeps what it held",
                    dir.display()
                ),
                None => String::new(),
            }
        );
    }
    if !study.failures.is_empty() {
        let names: Vec<&str> = study.failures.iter().map(|f| f.strategy.name()).collect();
        anyhow::bail!(
            "{} of {} strategies failed ({}); the others' results are above{}",
            names.len(),
            names.len() + study.results.len(),
            names.join(", "),
            if out.is_some() { " and written" } else { "" }
        );
    }
    Ok(())
}
