//! The `rlsweep` command line: parse, call the library, map errors to exit codes
//! (0 ok, 1 regression or verification failure, 2 bad input).

use clap::{Parser, Subcommand};
use rlsweep::{commands, Error};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "rlsweep",
    version,
    about = "Reproducible deep-RL sweeps: grids of runs, band plots, robust statistics, regression checks"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// List the runs of a sweep file, their ids, and what is done or still to do
    Plan {
        /// The sweep file (YAML)
        sweep: PathBuf,
        /// Output folder whose runs count as done (default: reports/<sweep name>/)
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Run every run of a sweep that is not complete yet (resumes), then report
    Sweep {
        /// The sweep file (YAML)
        sweep: PathBuf,
        /// Runs trained in parallel (default: the number of cores)
        #[arg(long)]
        jobs: Option<usize>,
        /// Redo runs that are already complete
        #[arg(long)]
        force: bool,
        /// Output folder (default: reports/<sweep name>/)
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Train one run, from a RunSpec (JSON) or one run of a sweep file
    Run {
        /// A RunSpec (.json or .yaml); with --run, a sweep file or a sweep folder's plan.json
        spec: PathBuf,
        /// With a sweep file or plan.json: the id (or a unique prefix) of the run to train
        #[arg(long)]
        run: Option<String>,
        /// Output folder (default: reports/runs; with --run, the sweep's folder)
        #[arg(long)]
        out: Option<PathBuf>,
        /// Redo the run even if it is already complete there
        #[arg(long)]
        force: bool,
    },
    /// Aggregate stored runs into summary CSVs, figures and index.html
    Report {
        /// A sweep output folder
        dir: PathBuf,
    },
    /// Regression check of final returns against a committed baseline
    Check {
        /// A sweep output folder
        dir: PathBuf,
        /// The baseline (JSON)
        #[arg(long)]
        baseline: PathBuf,
    },
    /// Re-run K stored runs and compare their output hashes
    Verify {
        /// A sweep output folder
        dir: PathBuf,
        /// How many runs to re-run
        #[arg(long)]
        sample: Option<String>,
    },
    /// Done / running / failed / to-do runs of a sweep folder
    Status {
        /// A sweep output folder
        dir: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    rlsweep::runtime::init();
    match dispatch(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("rlsweep: error: {err}");
            ExitCode::from(err.exit_code())
        }
    }
}

fn dispatch(command: Command) -> Result<(), Error> {
    match command {
        Command::Run { spec, run: None, out, force } => {
            println!("{}", commands::run(&spec, out.as_deref(), force)?.display());
        }
        Command::Run { spec, run: Some(id), out, force } => {
            println!("{}", commands::run_from_plan(&spec, &id, out.as_deref(), force)?.display());
        }
        Command::Plan { sweep, out } => commands::plan(&sweep, out.as_deref())?,
        Command::Sweep { sweep, jobs, force, out } => {
            commands::sweep(&sweep, out.as_deref(), jobs, force)?;
        }
        Command::Status { dir } => commands::status(&dir)?,
        Command::Report { dir } => println!("{}", commands::report(&dir)?.display()),
        Command::Check { .. } => return Err(Error::NotImplemented("check")),
        Command::Verify { .. } => return Err(Error::NotImplemented("verify")),
    }
    Ok(())
}
