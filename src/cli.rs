//! The command line: every command's arguments (clap derive) and their value parsers.

use emsopt_core::strategy::Case;
use std::path::PathBuf;

#[derive(clap::Parser)]
#[command(
    name = "emsopt",
    version = emsopt_io::version(),
    about = "Optimal energy management of a car's 14 V power net"
)]
pub(crate) struct Cli {
    /// Show no progress bars (they are shown only when stderr is a terminal anyway).
    #[arg(long, short, global = true)]
    pub(crate) quiet: bool,
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(clap::Subcommand)]
pub(crate) enum Command {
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
pub(crate) struct RunArgs {
    /// Scenario TOML file; the bundled default when omitted.
    pub(crate) scenario: Option<PathBuf>,
    /// Write summary.json and one time-series CSV per strategy here.
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// Print the summary as one JSON object instead of a table.
    #[arg(long)]
    pub(crate) json: bool,
    /// Also run DP1 (and DP2 when a case-2 strategy runs), the global optima, and give
    /// every strategy's gap to its case's DP.
    #[arg(long)]
    pub(crate) with_dp: bool,
    /// Also rerun DP1 at a quarter, half and the full SOC grid and show the fuel
    /// converging.
    #[arg(long)]
    pub(crate) dp_convergence: bool,
    /// With --out: the alternator-torque zoom window, START:END in s (default: 120 s
    /// from 10 s before the first eSC burst).
    #[arg(long, value_parser = parse_window, requires = "out")]
    pub(crate) zoom: Option<(f64, f64)>,
    /// With --out: write no figures and no report.html.
    #[arg(long)]
    pub(crate) no_report: bool,
}

#[derive(clap::Args)]
pub(crate) struct EnergyArgs {
    /// Bundled cycle name or CSV path.
    #[arg(long)]
    pub(crate) cycle: String,
    /// Vehicle TOML file (keys: mass_kg, drag_coefficient, frontal_area_m2,
    /// rolling_resistance or coast-down f0_n, f1_n_per_kmh, f2_n_per_kmh2, wheel_radius_m,
    /// rotating_inertia_kgm2, air_density_kgm3, gravity_mps2) or a FASTSim 3 vehicle YAML;
    /// the ADVISOR small car when omitted.
    #[arg(long)]
    pub(crate) vehicle: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub(crate) json: bool,
}

#[derive(clap::Args)]
pub(crate) struct PlotArgs {
    /// Time-series CSV files.
    #[arg(required = true)]
    pub(crate) files: Vec<PathBuf>,
    /// A column to plot (repeat for more panels).
    #[arg(long = "y", required = true)]
    pub(crate) y: Vec<String>,
    /// The x column.
    #[arg(long, default_value = "time_s")]
    pub(crate) x: String,
    /// Output file, .svg or .png; default: beside the first file, named after it and
    /// the columns, .svg.
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
}

#[derive(clap::Subcommand)]
pub(crate) enum FmuCommand {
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
pub(crate) struct SweepArgs {
    #[command(subcommand)]
    pub(crate) command: Option<SweepCommand>,
    /// Sweep TOML file (a base scenario and axes of scenario keys).
    pub(crate) file: Option<PathBuf>,
    /// Output folder (created if missing); default: SWEEP_sweep beside the file, or
    /// SWEEP_sweep_shardK-of-N with --shard.
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// Run only shard K of N (1-based): the points whose index is K−1 modulo N. `auto`: the
    /// shard of this Slurm array task (SLURM_ARRAY_TASK_ID within the array, N its task
    /// count); `auto/N`: also of a Kubernetes Indexed Job (K = JOB_COMPLETION_INDEX + 1).
    #[arg(long, value_parser = emsopt_io::sweep::parse_shard)]
    pub(crate) shard: Option<(usize, usize)>,
    /// Discard the results already in the output folder when they came from a sweep over
    /// another base (another base scenario, strategies, base data file or emsopt version)
    /// and start afresh; without it such a folder is refused. A folder of the same base
    /// needs no flag: its finished points are kept and only the new points run.
    #[arg(long)]
    pub(crate) fresh: bool,
    /// Print what the sweep's scheduler jobs need, as JSON (points, strategies, the longest
    /// cycle, the memory per task from the measured peaks of its strategies, the memory of
    /// the merge), and run nothing. deploy/slurm/submit.sh sizes its jobs with it.
    #[arg(long, conflicts_with_all = ["out", "shard", "fresh"])]
    pub(crate) plan: bool,
}

#[derive(clap::Subcommand)]
pub(crate) enum SweepCommand {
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

#[derive(clap::Subcommand)]
pub(crate) enum ScenarioCommand {
    /// Print a scenario fully resolved (every default written out) as TOML.
    Show {
        /// Scenario TOML file; the bundled default when omitted.
        scenario: Option<PathBuf>,
    },
}

/// A case study by its number, 1 or 2.
pub(crate) fn parse_case(s: &str) -> std::result::Result<Case, String> {
    s.trim()
        .parse::<i64>()
        .ok()
        .and_then(Case::from_number)
        .ok_or_else(|| {
            format!("'{s}': expected 1 (RT1, battery only) or 2 (RT2, battery and supercapacitor)")
        })
}

/// `START:END` in seconds.
pub(crate) fn parse_window(s: &str) -> std::result::Result<(f64, f64), String> {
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
