//! `emsopt`: the command-line program, thin over `emsopt-io` and `emsopt-core`: the
//! arguments ([`cli`]), progress bars ([`progress`]) and one module per command
//! ([`commands`]).

mod cli;
mod commands;
mod progress;

use anyhow::Result;
use clap::Parser;
use cli::{Cli, Command, FmuCommand, ScenarioCommand};
use commands::load;
use progress::Bars;
use std::process::ExitCode;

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
        Command::Run(args) => commands::run::run(args, &bars),
        Command::Energy(args) => commands::energy::energy(args),
        Command::Scenario {
            command: ScenarioCommand::Show { scenario },
        } => {
            let (s, label, base) = load(scenario.as_deref())?;
            print!("{}", s.build(&label, &base)?.scenario.to_toml());
            Ok(())
        }
        Command::Plot(args) => commands::plot::plot(args),
        Command::Sweep(args) => commands::sweep::sweep(args, &bars),
        Command::Fmu {
            command:
                FmuCommand::Build {
                    scenario,
                    case,
                    out,
                },
        } => commands::fmu::fmu_build(scenario.as_deref(), case, &out),
        Command::List => {
            commands::list::list();
            Ok(())
        }
        Command::Completions { shell } => {
            let mut cmd = <Cli as clap::CommandFactory>::command();
            clap_complete::generate(shell, &mut cmd, "emsopt", &mut std::io::stdout());
            Ok(())
        }
        Command::Manpage { dir } => commands::manpage::manpage(dir.as_deref()),
    }
}
