//! `emsopt`: the command-line program. Thin over `emsopt-io` and `emsopt-core`.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use emsopt_core::vehicle::{wheel_energy, Vehicle};
use emsopt_io::bundled;
use emsopt_io::csvio::CsvFile;
use emsopt_io::output::{prepare_dir, write_all, Summary};
use emsopt_io::scenario::Scenario;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "emsopt",
    version,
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
    Run {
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
        #[arg(long, value_parser = parse_window)]
        zoom: Option<(f64, f64)>,
        /// With --out: write no figures and no report.html.
        #[arg(long)]
        no_report: bool,
    },
    /// Duration, distance and wheel energies of a cycle.
    Energy {
        /// Bundled cycle name or CSV path.
        #[arg(long)]
        cycle: String,
        /// Vehicle TOML file (keys: mass_kg, drag_coefficient, frontal_area_m2,
        /// rolling_resistance, wheel_radius_m, rotating_inertia_kgm2, air_density_kgm3,
        /// gravity_mps2); the ADVISOR small car when omitted.
        #[arg(long)]
        vehicle: Option<PathBuf>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Scenario files.
    Scenario {
        #[command(subcommand)]
        command: ScenarioCommand,
    },
    /// Plot columns of time-series CSVs (as `run --out` writes them): one panel per
    /// column, one curve per file.
    Plot {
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
    },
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
}

#[derive(Subcommand)]
enum FmuCommand {
    /// Write an FMU of RT1 (--case 1) or RT2 (--case 2) with the scenario's model and gains.
    /// Needs the FMU library built beside this program: cargo build --release -p emsopt-fmu.
    Build {
        /// Scenario TOML file; the bundled default when omitted.
        scenario: Option<PathBuf>,
        /// 1: RT1 (battery only), 2: RT2 (battery and supercapacitor).
        #[arg(long, value_parser = clap::value_parser!(i32).range(1..=2))]
        case: i32,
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
    /// Run only shard K of N (1-based): the points whose index is K−1 modulo N.
    #[arg(long, value_parser = emsopt_io::sweep::parse_shard)]
    shard: Option<(usize, usize)>,
    /// Discard the results already in the output folder when they came from another sweep
    /// (another base scenario, strategies, points, data files or emsopt version) and start
    /// afresh; without it such a folder is refused.
    #[arg(long)]
    fresh: bool,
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

/// The FMU's shared library: $EMSOPT_FMU_LIBRARY, else libemsopt_fmu.so beside this program
/// (where cargo builds it) or in `../lib/emsopt/` (where `install.sh` puts it).
fn fmu_library() -> Result<PathBuf> {
    if let Some(p) = std::env::var_os("EMSOPT_FMU_LIBRARY") {
        return Ok(PathBuf::from(p));
    }
    let exe = std::env::current_exe().context("cannot locate this program")?;
    let dir = exe.parent().map(Path::to_path_buf).unwrap_or_default();
    let places = [
        dir.join("libemsopt_fmu.so"),
        dir.join("../lib/emsopt/libemsopt_fmu.so"),
        dir.join("../libemsopt_fmu.so"),
    ];
    for p in &places {
        if p.exists() {
            return Ok(p.clone());
        }
    }
    anyhow::bail!(
        "no libemsopt_fmu.so beside {} nor in its ../lib/emsopt/: install with ./install.sh (which puts it there), or build it with `cargo build --release -p emsopt-fmu`, or set EMSOPT_FMU_LIBRARY to its path",
        exe.display()
    )
}

/// Files packed into an FMU's resources: `(path inside resources/, bytes)`.
type DataFiles = Vec<(String, Vec<u8>)>;

/// The data files a scenario names by path (relative to `base`), to pack into an FMU's
/// resources: the scenario with those values renamed `data/<k>_<file name>` (the FMU
/// resolves them in its resources folder, wherever it is unpacked), and the files.
fn pack_data_files(s: &Scenario, base: &Path) -> Result<(Scenario, DataFiles)> {
    fn walk(v: &mut toml::Value, base: &Path, out: &mut DataFiles) -> Result<()> {
        match v {
            toml::Value::String(text) => {
                let path = base.join(&*text);
                if path.is_file() {
                    let bytes = std::fs::read(&path)
                        .with_context(|| format!("{}: cannot read a data file", path.display()))?;
                    let name = path
                        .file_name()
                        .map_or("data".into(), |n| n.to_string_lossy().into_owned());
                    let inside = match out.iter().find(|(_, b)| *b == bytes) {
                        Some((n, _)) => n.clone(),
                        None => {
                            let n = format!("data/{}_{name}", out.len());
                            out.push((n.clone(), bytes));
                            n
                        }
                    };
                    *text = inside;
                }
            }
            toml::Value::Array(a) => {
                for x in a {
                    walk(x, base, out)?;
                }
            }
            toml::Value::Table(t) => {
                for (_, x) in t.iter_mut() {
                    walk(x, base, out)?;
                }
            }
            _ => {}
        }
        Ok(())
    }
    let mut table = toml::Value::try_from(s).context("cannot represent the scenario")?;
    let mut data = Vec::new();
    walk(&mut table, base, &mut data)?;
    let packed: Scenario = table
        .try_into()
        .context("cannot represent the scenario with its packed data files")?;
    Ok((packed, data))
}

/// Checks that `bytes` (read from `path`) are an FMU library: a 64-bit little-endian ELF
/// shared object whose dynamic symbol table defines `fmi2Instantiate`.
fn check_fmu_library(path: &Path, bytes: &[u8]) -> Result<()> {
    let why = match elf_defines(bytes, b"fmi2Instantiate") {
        Ok(true) => return Ok(()),
        Ok(false) => "a shared object that does not define fmi2Instantiate",
        Err(why) => why,
    };
    anyhow::bail!(
        "{}: not an FMU library ({why}); give the libemsopt_fmu.so that `cargo build --release -p emsopt-fmu` builds",
        path.display()
    )
}

/// Whether a 64-bit little-endian ELF shared object defines the dynamic symbol `name`;
/// `Err` says why `bytes` are not such an object. Reads with bounds checks only.
fn elf_defines(bytes: &[u8], name: &[u8]) -> std::result::Result<bool, &'static str> {
    let get = |at: usize, n: usize| bytes.get(at..at.checked_add(n)?);
    let u16_at = |at| get(at, 2).map(|b| u16::from_le_bytes([b[0], b[1]]));
    let u32_at = |at| get(at, 4).map(|b| u32::from_le_bytes(b.try_into().unwrap_or([0; 4])));
    let u64_at = |at| get(at, 8).map(|b| u64::from_le_bytes(b.try_into().unwrap_or([0; 8])));
    if get(0, 4) != Some(b"\x7fELF") {
        return Err("not an ELF file");
    }
    if get(4, 2) != Some(&[2, 1]) {
        return Err("not a 64-bit little-endian ELF file");
    }
    if u16_at(16) != Some(3) {
        return Err("an ELF file but not a shared object");
    }
    let bad = "a damaged ELF file";
    let shoff = u64_at(0x28).ok_or(bad)? as usize;
    let shentsize = u16_at(0x3A).ok_or(bad)? as usize;
    let shnum = u16_at(0x3C).ok_or(bad)? as usize;
    let section = |k: usize| -> Option<(u32, usize, usize, u32)> {
        let at = shoff.checked_add(k.checked_mul(shentsize)?)?;
        // sh_type, sh_offset, sh_size, sh_link
        Some((
            u32_at(at.checked_add(4)?)?,
            u64_at(at.checked_add(0x18)?)? as usize,
            u64_at(at.checked_add(0x20)?)? as usize,
            u32_at(at.checked_add(0x28)?)?,
        ))
    };
    for k in 0..shnum {
        let (kind, off, size, link) = section(k).ok_or(bad)?;
        if kind != 11 {
            continue; // SHT_DYNSYM
        }
        let (_, str_off, str_size, _) = section(link as usize).ok_or(bad)?;
        let strings = get(str_off, str_size).ok_or(bad)?;
        for sym in get(off, size).ok_or(bad)?.chunks_exact(24) {
            let name_at = u32::from_le_bytes([sym[0], sym[1], sym[2], sym[3]]) as usize;
            let shndx = u16::from_le_bytes([sym[6], sym[7]]);
            let found = strings
                .get(name_at..)
                .and_then(|t| t.split(|&c| c == 0).next())
                .is_some_and(|n| n == name);
            if found && shndx != 0 {
                return Ok(true);
            }
        }
    }
    Ok(false)
}

fn create_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("{}: cannot create the output folder", dir.display()))?;
    prepare_dir(dir)?;
    Ok(())
}

/// Writes results.jsonl (sorted), results.csv, sweep_summary.json and the figures of
/// `records` into `dir`, and prints the summary.
fn finish_sweep(
    dir: &Path,
    sweep: &emsopt_io::sweep::Sweep,
    records: &[emsopt_io::sweep::PointRecord],
) -> Result<()> {
    use emsopt_io::sweep;
    sweep::write_collated(dir, &sweep.axes, records)?;
    emsopt_report::write_sweep_figures(dir, &sweep.axes, records)?;
    let rob = sweep::robustness(records);
    let failed: Vec<&str> = records
        .iter()
        .filter(|r| r.error.is_some())
        .map(|r| r.point.as_str())
        .collect();
    println!("{} points, {} failed", records.len(), failed.len());
    println!("corrected saving against the baseline [%]:");
    println!(
        "  {:<8} {:>6} {:>9} {:>9} {:>9}",
        "strategy", "points", "mean", "min", "max"
    );
    for s in sweep::savings(records) {
        println!(
            "  {:<8} {:>6} {:>9.3} {:>9.3} {:>9.3}",
            s.strategy, s.points, s.mean_pct, s.min_pct, s.max_pct
        );
    }
    if !rob.is_empty() {
        println!("RT's gap to OPTI (corrected fuel), same default gains at every point:");
        for r in &rob {
            println!(
                "  {:<5} mean {:+.3} %, max {:+.3} % at {}; not charge sustaining (|ΔSOC| > 1 %) at {} of {} points",
                r.strategy, r.mean_gap_pct, r.max_gap_pct, r.max_gap_point, r.not_sustaining, r.points
            );
        }
    }
    for f in failed.iter().take(10) {
        println!("failed: {f}");
    }
    let j = serde_json::json!({
        "sweep": sweep.label,
        "axes": sweep.axes,
        "points": records.len(),
        "failed": failed,
        "rt_robustness": rob,
    });
    emsopt_io::output::write_atomic(
        &dir.join("sweep_summary.json"),
        serde_json::to_string_pretty(&j)?.as_bytes(),
    )?;
    println!("Results in {}", dir.display());
    Ok(())
}

fn sweep(args: SweepArgs, bars: &Bars) -> Result<()> {
    use emsopt_io::sweep::{self, Sweep};
    if let Some(SweepCommand::Merge { file, dirs, out }) = args.command {
        let sw = Sweep::read(&file)?;
        let mut all = Vec::new();
        for d in &dirs {
            let p = d.join(sweep::RESULTS_JSONL);
            if !p.exists() {
                anyhow::bail!(
                    "{}: no {} here: is it a shard's output folder?",
                    d.display(),
                    sweep::RESULTS_JSONL
                );
            }
            match sweep::read_manifest(d)? {
                Some(m) if m.fingerprint == sw.manifest.fingerprint => {}
                Some(m) => anyhow::bail!(
                    "{}: these results come from another sweep ({} by emsopt {}): the base scenario, strategies, points, a data file or the version differ from {}; merge only the shards of one sweep",
                    d.display(),
                    m.sweep,
                    m.emsopt_version,
                    file.display()
                ),
                None => anyhow::bail!(
                    "{}: no {} here, so what produced these results is unknown; rerun that shard",
                    d.display(),
                    sweep::MANIFEST_JSON
                ),
            }
            all.extend(sweep::load_records(&p, false)?);
        }
        let points: Vec<&sweep::Point> = sw.points.iter().collect();
        let (records, missing, dup, foreign) = sweep::collate(&points, all);
        println!(
            "merged {} of {} points from {} folders; {} missing, {} duplicate, {} not of this sweep",
            records.len(),
            points.len(),
            dirs.len(),
            missing.len(),
            dup.len(),
            foreign.len()
        );
        for (what, list) in [
            ("missing", &missing),
            ("duplicate", &dup),
            ("not of this sweep", &foreign),
        ] {
            for k in list.iter().take(20) {
                println!("  {what}: {k}");
            }
            if list.len() > 20 {
                println!("  … and {} more {what}", list.len() - 20);
            }
        }
        create_dir(&out)?;
        let bound = sweep::BoundDir::open(&sw, &out, args.fresh)?;
        finish_sweep(bound.path(), &sw, &records)?;
        if !(missing.is_empty() && dup.is_empty() && foreign.is_empty()) {
            anyhow::bail!(
                "the merge is incomplete ({} missing, {} duplicate, {} not of this sweep, listed above); {} holds the {} points found",
                missing.len(),
                dup.len(),
                foreign.len(),
                out.display(),
                records.len()
            );
        }
        return Ok(());
    }
    let file = args.file.ok_or_else(|| {
        anyhow::anyhow!("emsopt sweep: give a sweep file (emsopt sweep SWEEP.toml) or `merge`")
    })?;
    let sw = Sweep::read(&file)?;
    let (points, suffix) = match args.shard {
        Some((k, n)) => (sw.shard(k, n), format!("_shard{k}-of-{n}")),
        None => (sw.points.iter().collect(), String::new()),
    };
    let out = args.out.unwrap_or_else(|| {
        let stem = file
            .file_stem()
            .map_or("sweep".into(), |s| s.to_string_lossy().into_owned());
        file.with_file_name(format!("{stem}_sweep{suffix}"))
    });
    create_dir(&out)?;
    let bound = sweep::BoundDir::open(&sw, &out, args.fresh)?;
    if !bound.locked() {
        eprintln!(
            "note: {} is on a file system without file locks: run one sweep into it at a time",
            out.display()
        );
    }
    let t0 = std::time::Instant::now();
    let report = sweep::run(&sw, &points, &bound, bars)?;
    let secs = t0.elapsed().as_secs_f64();
    println!(
        "{} points: ran {} ({} failed), skipped {} already done; {:.1} s{}",
        points.len(),
        report.ran,
        report.failed,
        report.skipped,
        secs,
        if report.ran > 0 {
            format!(", {:.0} points/min", report.ran as f64 / secs * 60.0)
        } else {
            String::new()
        }
    );
    let records = sweep::load_records(&out.join(sweep::RESULTS_JSONL), true)?;
    let (records, missing, _, _) = sweep::collate(&points, records);
    if !missing.is_empty() {
        anyhow::bail!(
            "{} points are still missing from {}",
            missing.len(),
            out.display()
        );
    }
    finish_sweep(bound.path(), &sw, &records)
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

fn real_main() -> Result<()> {
    let cli = Cli::parse();
    let bars = Bars::new(cli.quiet);
    match cli.command {
        Command::Run {
            scenario,
            out,
            json,
            with_dp,
            dp_convergence,
            zoom,
            no_report,
        } => {
            // Created (with parents) and checked before any work; the run's files are staged
            // inside and moved in together at the end.
            let staged = out
                .as_deref()
                .map(emsopt_io::output::RunOutput::begin)
                .transpose()?;
            let (mut sc, label, base) = load(scenario.as_deref())?;
            if with_dp {
                let has = |sc: &Scenario, n: &str| {
                    sc.strategies.run.iter().any(|s| s.eq_ignore_ascii_case(n))
                };
                let case2 = sc.strategies.run.iter().any(|s| s.ends_with('2'));
                if !has(&sc, "DP1") {
                    sc.strategies.run.push("DP1".into());
                }
                if case2 && !has(&sc, "DP2") {
                    if sc.alternator.current_rate_limit_a_per_s.is_some() {
                        eprintln!(
                            "note: --with-dp runs DP1 only: DP2 does not model the alternator's rate limit (alternator.current_rate_limit_a_per_s)"
                        );
                    } else {
                        sc.strategies.run.push("DP2".into());
                    }
                }
            }
            let setup = sc.build(&label, &base)?;
            let study = emsopt_io::study::run_with(&setup, &bars)?;
            let mut summary = Summary::new(&setup, &study);
            if dp_convergence {
                let price = emsopt_io::output::correction_price(&study, 1).0;
                summary.dp_convergence = Some(emsopt_io::study::dp_convergence(&setup, price)?);
            }
            if let Some(staged) = staged {
                let dir = staged.path();
                let series = write_all(dir, &setup, &study, &summary)?;
                if !no_report {
                    let mut resolved = sc.clone();
                    resolved.resolve_vehicle(&base)?;
                    emsopt_report::write_report(dir, &summary, &resolved.to_toml(), &series, zoom)?;
                }
                staged.commit()?;
            }
            if json {
                println!("{}", summary.to_json());
            } else {
                print!("{}", summary.to_table());
                if let Some(dir) = &out {
                    println!("Results written to {}", dir.display());
                }
            }
            if !study.failures.is_empty() {
                let names: Vec<&str> = study.failures.iter().map(|f| f.name.as_str()).collect();
                anyhow::bail!(
                    "{} of {} strategies failed ({}); the others' results are above{}",
                    names.len(),
                    names.len() + study.results.len(),
                    names.join(", "),
                    if out.is_some() { " and written" } else { "" }
                );
            }
        }
        Command::Energy {
            cycle,
            vehicle,
            json,
        } => {
            let v = match &vehicle {
                Some(p) => {
                    let text = std::fs::read_to_string(p).with_context(|| {
                        format!("{}: cannot read the vehicle file", p.display())
                    })?;
                    let v: Vehicle = toml::from_str(&text).map_err(|e| {
                        anyhow::anyhow!("{}: {}", p.display(), e.to_string().trim_end())
                    })?;
                    v.validate().with_context(|| p.display().to_string())?;
                    v
                }
                None => Vehicle::default(),
            };
            let c = if cycle.ends_with(".csv") || cycle.contains('/') {
                let name = Path::new(&cycle)
                    .file_stem()
                    .map_or(cycle.clone(), |s| s.to_string_lossy().into_owned());
                emsopt_io::readers::cycle(&CsvFile::read(Path::new(&cycle))?, &name)?
            } else {
                let b = bundled::find(bundled::CYCLES, &cycle).ok_or_else(|| {
                    anyhow::anyhow!(
                        "--cycle: no bundled cycle named '{cycle}'; bundled ones are: {}. To use your own, give a path ending in .csv",
                        bundled::names(bundled::CYCLES)
                    )
                })?;
                emsopt_io::readers::cycle(
                    &CsvFile::parse(&format!("bundled:{}", b.file), b.text)?,
                    b.name,
                )?
            };
            let e = wheel_energy(&v, &c);
            if json {
                let j = serde_json::json!({
                    "cycle": c.name,
                    "duration_s": e.duration_s,
                    "distance_km": e.distance_m / 1000.0,
                    "traction_kj": e.traction_j / 1000.0,
                    "drag_kj": e.drag_j / 1000.0,
                    "rolling_kj": e.rolling_j / 1000.0,
                    "braking_kj": e.braking_j / 1000.0,
                    "climbing_kj": e.climbing_j / 1000.0,
                    "kinetic_change_kj": e.kinetic_change_j / 1000.0,
                });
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
            }
        }
        Command::Scenario {
            command: ScenarioCommand::Show { scenario },
        } => {
            let (mut s, label, base) = load(scenario.as_deref())?;
            s.build(&label, &base)?;
            s.resolve_vehicle(&base)?;
            print!("{}", s.to_toml());
        }
        Command::Plot { files, y, x, out } => {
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
        }
        Command::Sweep(args) => sweep(args, &bars)?,
        Command::Fmu {
            command:
                FmuCommand::Build {
                    scenario,
                    case,
                    out,
                },
        } => {
            let (mut s, label, base) = load(scenario.as_deref())?;
            let setup = s.build(&label, &base)?;
            s.resolve_vehicle(&base)?;
            let lib = fmu_library()?;
            let so = std::fs::read(&lib)
                .with_context(|| format!("{}: cannot read the FMU library", lib.display()))?;
            check_fmu_library(&lib, &so)?;
            let sc = &setup.scenario;
            let (b, soc) = if case == 2 {
                (sc.strategies.rt2.battery, sc.initial.soc_case2_pct)
            } else {
                (sc.strategies.rt1, sc.initial.soc_case1_pct)
            };
            let c = sc.strategies.rt2.supercap;
            let starts = emsopt_fmu_model::package::Starts {
                battery: (b.s0, b.kp, b.ki),
                supercap: (c.s0, c.kp, c.ki),
                soc: soc / 100.0,
                u_c: sc.initial.supercap_voltage_v,
                idle_radps: setup.powertrain.engine.idle_speed,
                duration_s: setup.drive.duration_s(),
            };
            let (packed, data) = pack_data_files(&s, &base)?;
            let bytes =
                emsopt_fmu_model::package::write_fmu(case, &packed.to_toml(), &starts, &so, &data)
                    .context("cannot assemble the FMU")?;
            emsopt_io::output::write_atomic(&out, &bytes)?;
            println!(
                "{}: RT{case} FMU, {} bytes ({} bytes of it the library {})",
                out.display(),
                bytes.len(),
                so.len(),
                lib.display()
            );
        }
        Command::List => {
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
    }
    Ok(())
}
