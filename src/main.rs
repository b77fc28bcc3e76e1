//! `emsopt`: the command-line program. Thin over `emsopt-io` and `emsopt-core`.

use anyhow::Result;
use clap::{Parser, Subcommand};
use emsopt_core::strategy::Case;
use emsopt_core::vehicle::{wheel_energy, Vehicle};
use emsopt_io::bundled;
use emsopt_io::runner::RunOptions;
use emsopt_io::scenario::Scenario;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "emsopt",
    version = emsopt_io::version(),
    about = "Optimal energy management of a car's 14 V power net"
)]
struct Cli {
    /// Show no progress bars (they are shown only when stderr is a terminal anyway).
    #[arg(long, short, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

/// Progress bars on stderr for the long solves, when stderr is a terminal.
struct Bars {
    on: bool,
    bar: std::sync::Mutex<Option<indicatif::ProgressBar>>,
}

impl Bars {
    fn new(quiet: bool) -> Self {
        use std::io::IsTerminal;
        Bars {
            on: !quiet && std::io::stderr().is_terminal(),
            bar: std::sync::Mutex::new(None),
        }
    }
}

impl emsopt_core::progress::Progress for Bars {
    fn start(&self, what: &str, total: u64) {
        if !self.on {
            return;
        }
        let (bar, template) = if total > 0 {
            (
                indicatif::ProgressBar::new(total),
                "{msg:32} [{bar:40}] {pos}/{len} {elapsed_precise}",
            )
        } else {
            (
                indicatif::ProgressBar::new_spinner(),
                "{spinner} {msg:32} {pos} {elapsed_precise}",
            )
        };
        if let Ok(style) = indicatif::ProgressStyle::with_template(template) {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.set_message(what.to_string());
        bar.enable_steady_tick(std::time::Duration::from_millis(120));
        if let Ok(mut b) = self.bar.lock() {
            *b = Some(bar);
        }
    }

    fn advance(&self, n: u64) {
        if let Ok(b) = self.bar.lock() {
            if let Some(b) = b.as_ref() {
                b.inc(n);
            }
        }
    }

    fn finish(&self) {
        if let Ok(mut b) = self.bar.lock() {
            if let Some(b) = b.take() {
                b.finish_and_clear();
            }
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Run the strategies of a scenario (default: the bundled paper setting).
    Run(RunArgs),
    /// Duration, distance and wheel energies of a cycle.
    Energy(EnergyArgs),
    /// Scenario files.
    Scenario {
        #[command(subcommand)]
        command: ScenarioCommand,
    },
    /// Plot columns of time-series CSVs (as `run --out` writes them): one panel per
    /// column, one curve per file.
    Plot(PlotArgs),
    /// Design sweeps: run a sweep file (resumable: rerun the same command after an
    /// interruption), or merge the outputs of its shards.
    Sweep(SweepArgs),
    /// FMI 2.0 co-simulation FMUs of the causal controllers.
    Fmu {
        #[command(subcommand)]
        command: FmuCommand,
    },
    /// List the bundled data.
    List,
    /// Shell completions on standard output, e.g. `emsopt completions bash >
    /// ~/.local/share/bash-completion/completions/emsopt` (install.sh installs them).
    Completions {
        /// bash, zsh, fish, elvish or powershell.
        shell: clap_complete::Shell,
    },
    /// The manual page (roff) on standard output (`emsopt manpage > emsopt.1; man
    /// ./emsopt.1`), or with --dir one page per command (emsopt.1, emsopt-run.1, …) written
    /// there; install.sh installs them under share/man/man1/.
    Manpage {
        /// Write emsopt.1 and a page per subcommand into this existing folder.
        #[arg(long)]
        dir: Option<PathBuf>,
    },
}

#[derive(clap::Args)]
struct RunArgs {
    /// Scenario TOML file; the bundled default when omitted.
    scenario: Option<PathBuf>,
    /// Write summary.json and one time-series CSV per strategy here.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print the summary as one JSON object instead of a table.
    #[arg(long)]
    json: bool,
    /// Also run DP1 (and DP2 when a case-2 strategy runs), the global optima, and give
    /// every strategy's gap to its case's DP.
    #[arg(long)]
    with_dp: bool,
    /// Also rerun DP1 at a quarter, half and the full SOC grid and show the fuel
    /// converging.
    #[arg(long)]
    dp_convergence: bool,
    /// With --out: the alternator-torque zoom window, START:END in s (default: 120 s
    /// from 10 s before the first eSC burst).
    #[arg(long, value_parser = parse_window, requires = "out")]
    zoom: Option<(f64, f64)>,
    /// With --out: write no figures and no report.html.
    #[arg(long)]
    no_report: bool,
}

#[derive(clap::Args)]
struct EnergyArgs {
    /// Bundled cycle name or CSV path.
    #[arg(long)]
    cycle: String,
    /// Vehicle TOML file (keys: mass_kg, drag_coefficient, frontal_area_m2,
    /// rolling_resistance or coast-down f0_n, f1_n_per_kmh, f2_n_per_kmh2, wheel_radius_m,
    /// rotating_inertia_kgm2, air_density_kgm3, gravity_mps2) or a FASTSim 3 vehicle YAML;
    /// the ADVISOR small car when omitted.
    #[arg(long)]
    vehicle: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args)]
struct PlotArgs {
    /// Time-series CSV files.
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// A column to plot (repeat for more panels).
    #[arg(long = "y", required = true)]
    y: Vec<String>,
    /// The x column.
    #[arg(long, default_value = "time_s")]
    x: String,
    /// Output file, .svg or .png; default: beside the first file, named after it and
    /// the columns, .svg.
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(Subcommand)]
enum FmuCommand {
    /// Write an FMU of RT1 (--case 1) or RT2 (--case 2) with the scenario's model and gains.
    /// Needs the FMU library built beside this program: cargo build --release -p emsopt-fmu.
    Build {
        /// Scenario TOML file; the bundled default when omitted.
        scenario: Option<PathBuf>,
        /// 1: RT1 (battery only), 2: RT2 (battery and supercapacitor).
        #[arg(long, value_parser = parse_case)]
        case: Case,
        /// The FMU file to write.
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
struct SweepArgs {
    #[command(subcommand)]
    command: Option<SweepCommand>,
    /// Sweep TOML file (a base scenario and axes of scenario keys).
    file: Option<PathBuf>,
    /// Output folder (created if missing); default: SWEEP_sweep beside the file, or
    /// SWEEP_sweep_shardK-of-N with --shard.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Run only shard K of N (1-based): the points whose index is K−1 modulo N. `auto`: the
    /// shard of this Slurm array task (SLURM_ARRAY_TASK_ID within the array, N its task
    /// count); `auto/N`: also of a Kubernetes Indexed Job (K = JOB_COMPLETION_INDEX + 1).
    #[arg(long, value_parser = emsopt_io::sweep::parse_shard)]
    shard: Option<(usize, usize)>,
    /// Discard the results already in the output folder when they came from a sweep over
    /// another base (another base scenario, strategies, base data file or emsopt version)
    /// and start afresh; without it such a folder is refused. A folder of the same base
    /// needs no flag: its finished points are kept and only the new points run.
    #[arg(long)]
    fresh: bool,
    /// Print what the sweep's scheduler jobs need, as JSON (points, strategies, the longest
    /// cycle, the memory per task from the measured peaks of its strategies, the memory of
    /// the merge), and run nothing. deploy/slurm/submit.sh sizes its jobs with it.
    #[arg(long, conflicts_with_all = ["out", "shard", "fresh"])]
    plan: bool,
}

#[derive(Subcommand)]
enum SweepCommand {
    /// Join the outputs of a sweep's shards, reporting missing and duplicate points.
    Merge {
        /// The sweep file the shards ran.
        file: PathBuf,
        /// The shards' output folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Folder for the merged results (created if missing).
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Subcommand)]
enum ScenarioCommand {
    /// Print a scenario fully resolved (every default written out) as TOML.
    Show {
        /// Scenario TOML file; the bundled default when omitted.
        scenario: Option<PathBuf>,
    },
}

/// Writes the figures of a collation into `dir` and prints its summary.
fn finish_sweep(dir: &Path, collated: &emsopt_io::sweep::Collated) -> Result<()> {
    emsopt_report::write_sweep_figures(dir, &collated.digest)?;
    print!("{}", collated.summary.to_text());
    println!("Results in {}", dir.display());
    Ok(())
}

fn sweep(args: SweepArgs, bars: &Bars) -> Result<()> {
    use emsopt_io::sweep::{self, Sweep};
    // What binding kept goes with the run's report; a warning to stderr.
    let mut say = |note: &sweep::Note| match note {
        sweep::Note::Grown(t) => println!("{t}"),
        sweep::Note::Unlocked(t) => eprintln!("{t}"),
    };
    if let Some(SweepCommand::Merge { file, dirs, out }) = args.command {
        let sw = Sweep::read(&file)?;
        let merged = sweep::merge_into(&sw, &dirs, &out, args.fresh, &mut say)?;
        let m = &merged.collated;
        print!("{}", m.merge_text(sw.points.len(), dirs.len()));
        finish_sweep(merged.folder.path(), m)?;
        if !m.is_complete() {
            anyhow::bail!(
                "the merge is incomplete ({} missing, {} duplicate, {} not of this sweep, listed above); {} holds the {} points found",
                m.missing.len(),
                m.duplicate.len(),
                m.foreign.len(),
                out.display(),
                m.found
            );
        }
        return Ok(());
    }
    let file = args.file.ok_or_else(|| {
        anyhow::anyhow!("emsopt sweep: give a sweep file (emsopt sweep SWEEP.toml) or `merge`")
    })?;
    let sw = Sweep::read(&file)?;
    if args.plan {
        println!("{}", serde_json::to_string_pretty(&sw.plan()?)?);
        return Ok(());
    }
    if let Some((k, n)) = args.shard {
        println!("shard {k} of {n}");
    }
    let points = sweep::points_of(&sw, args.shard);
    let out = args
        .out
        .unwrap_or_else(|| sweep::default_out(&file, args.shard));
    let done = sweep::run_into(&sw, &points, &out, args.fresh, bars, &mut say)?;
    println!("{}", done.to_text(points.len()));
    finish_sweep(done.folder.path(), &done.collated)
}

/// A case study by its number, 1 or 2.
fn parse_case(s: &str) -> std::result::Result<Case, String> {
    s.trim()
        .parse::<i64>()
        .ok()
        .and_then(Case::from_number)
        .ok_or_else(|| {
            format!("'{s}': expected 1 (RT1, battery only) or 2 (RT2, battery and supercapacitor)")
        })
}

/// `START:END` in seconds.
fn parse_window(s: &str) -> std::result::Result<(f64, f64), String> {
    let bad = || format!("'{s}': expected START:END in seconds with START < END, e.g. 200:320");
    let (a, b) = s.split_once(':').ok_or_else(bad)?;
    let (a, b): (f64, f64) = (
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    );
    if a.is_finite() && b.is_finite() && a < b {
        Ok((a, b))
    } else {
        Err(bad())
    }
}

fn load(path: Option<&Path>) -> Result<(Scenario, String, PathBuf)> {
    match path {
        Some(p) => {
            let s = Scenario::read(p)?;
            let base = p.parent().map(Path::to_path_buf).unwrap_or_default();
            Ok((s, p.display().to_string(), base))
        }
        None => Ok((
            Scenario::default(),
            "bundled default scenario".into(),
            PathBuf::from("."),
        )),
    }
}

fn main() -> ExitCode {
    // Output piped into `head` and closed: end quietly, as Unix tools do, instead of
    // panicking in println! on the broken pipe.
    #[cfg(unix)]
    #[allow(
        unsafe_code,
        reason = "libc::signal, the one call of the binary into C"
    )]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    match real_main() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// `EMSOPT_CPU`: `baseline` runs the hot loops' baseline build only, for comparing it with
/// the AVX2 build (the same bits); unset or `auto`, the best the processor has.
fn cpu_from_env() -> Result<()> {
    match std::env::var("EMSOPT_CPU") {
        Err(std::env::VarError::NotPresent) => Ok(()),
        Ok(v) => emsopt_core::cpu::Choice::parse(&v)
            .map(emsopt_core::cpu::Choice::apply)
            .map_err(|e| anyhow::anyhow!("EMSOPT_CPU = {e}; unset is auto")),
        Err(e) => anyhow::bail!("EMSOPT_CPU: {e}: use \"baseline\" or \"auto\""),
    }
}

fn real_main() -> Result<()> {
    let cli = Cli::parse();
    cpu_from_env()?;
    let bars = Bars::new(cli.quiet);
    match cli.command {
        Command::Run(args) => run(args, &bars),
        Command::Energy(args) => energy(args),
        Command::Scenario {
            command: ScenarioCommand::Show { scenario },
        } => {
            let (s, label, base) = load(scenario.as_deref())?;
            print!("{}", s.build(&label, &base)?.scenario.to_toml());
            Ok(())
        }
        Command::Plot(args) => plot(args),
        Command::Sweep(args) => sweep(args, &bars),
        Command::Fmu {
            command:
                FmuCommand::Build {
                    scenario,
                    case,
                    out,
                },
        } => fmu_build(scenario.as_deref(), case, &out),
        Command::List => {
            list();
            Ok(())
        }
        Command::Completions { shell } => {
            let mut cmd = <Cli as clap::CommandFactory>::command();
            clap_complete::generate(shell, &mut cmd, "emsopt", &mut std::io::stdout());
            Ok(())
        }
        Command::Manpage { dir } => manpage(dir.as_deref()),
    }
}

/// `emsopt manpage`: the top page on standard output, or every command's page into `dir`
/// (each written whole, then renamed into place).
fn manpage(dir: Option<&Path>) -> Result<()> {
    let mut cmd = <Cli as clap::CommandFactory>::command().disable_help_subcommand(true);
    cmd.build();
    let Some(dir) = dir else {
        let mut page = Vec::new();
        clap_mangen::Man::new(cmd).render(&mut page)?;
        std::io::Write::write_all(&mut std::io::stdout(), &page)?;
        return Ok(());
    };
    if !dir.is_dir() {
        anyhow::bail!(
            "--dir {}: not an existing folder; create it first (mkdir -p)",
            dir.display()
        );
    }
    fn pages(cmd: &clap::Command, out: &mut Vec<(String, Vec<u8>)>) -> std::io::Result<()> {
        for sub in cmd.get_subcommands().filter(|s| !s.is_hide_set()) {
            pages(sub, out)?;
        }
        let man = clap_mangen::Man::new(cmd.clone());
        let mut page = Vec::new();
        man.render(&mut page)?;
        out.push((man.get_filename(), page));
        Ok(())
    }
    let mut all = Vec::new();
    pages(&cmd, &mut all)?;
    for (name, page) in &all {
        emsopt_io::output::write_atomic(&dir.join(name), page)?;
    }
    println!("wrote {} manual pages into {}", all.len(), dir.display());
    Ok(())
}

/// `emsopt run`.
fn run(args: RunArgs, bars: &Bars) -> Result<()> {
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

/// `emsopt energy`.
fn energy(args: EnergyArgs) -> Result<()> {
    let EnergyArgs {
        cycle,
        vehicle,
        json,
    } = args;
    let (v, note) = match &vehicle {
        Some(p) => emsopt_io::scenario::read_vehicle_file(p)?,
        None => (Vehicle::default(), None),
    };
    let notes: Vec<String> = note.into_iter().collect();
    let (c, _) = emsopt_io::scenario::read_cycle(&cycle, Path::new(""), "--cycle")?;
    let e = wheel_energy(&v, &c);
    if json {
        let j = emsopt_io::output::energy_json(&c, &e, &notes);
        println!("{}", serde_json::to_string_pretty(&j)?);
    } else {
        println!(
            "cycle {}: {:.0} s, {:.3} km",
            c.name,
            e.duration_s,
            e.distance_m / 1000.0
        );
        println!(
            "  traction  {:>10.1} kJ (positive wheel energy)",
            e.traction_j / 1000.0
        );
        println!("  drag      {:>10.1} kJ", e.drag_j / 1000.0);
        println!("  rolling   {:>10.1} kJ", e.rolling_j / 1000.0);
        println!(
            "  braking   {:>10.1} kJ (to be taken at the wheels)",
            e.braking_j / 1000.0
        );
        if e.climbing_j != 0.0 {
            println!("  climbing  {:>10.1} kJ", e.climbing_j / 1000.0);
        }
        for n in &notes {
            println!("note: {n}");
        }
    }
    Ok(())
}

/// `emsopt plot`.
fn plot(args: PlotArgs) -> Result<()> {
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

/// `emsopt fmu build`.
fn fmu_build(scenario: Option<&Path>, case: Case, out: &Path) -> Result<()> {
    let (s, label, base) = load(scenario)?;
    let fmu = emsopt_fmu_model::assemble::build(&s, &label, &base, case, None)?;
    emsopt_io::output::write_atomic(out, &fmu.bytes)?;
    println!(
        "{}: RT{} FMU, {} bytes ({} bytes of it the linux64 library {})",
        out.display(),
        case.number(),
        fmu.bytes.len(),
        fmu.library_bytes,
        fmu.library.display()
    );
    match &fmu.win64 {
        Some((p, n)) => println!("  win64 library {} ({n} bytes)", p.display()),
        None => eprintln!(
            "note: linux64 only: no emsopt_fmu.dll found (./install.sh builds one when the mingw-w64 toolchain and Rust's x86_64-pc-windows-gnu target are installed; or set EMSOPT_FMU_LIBRARY_WIN64)"
        ),
    }
    Ok(())
}

/// `emsopt list`.
fn list() {
    println!("cycles:");
    for b in bundled::CYCLES {
        println!("  {:<22} {}", b.name, b.provenance);
    }
    println!("engines:");
    for (b, _) in bundled::ENGINES {
        println!("  {:<22} {}", b.name, b.provenance);
    }
    println!("batteries:");
    for b in bundled::BATTERIES {
        println!("  {:<22} {}", b.name, b.provenance);
    }
}
