//! The `rlsweep` command line: parse, call the library, map errors to exit codes
//! (0 ok, 1 regression or verification failure, 2 bad input, 75 stopped by a
//! signal with the runs in flight checkpointed).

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

/// Where the runs of a sweep train.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Backend {
    /// A rayon pool on this machine
    Local,
    /// One Slurm job array (sbatch, squeue)
    Slurm,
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
        /// Runs trained in parallel (default: the number of cores; local backend)
        #[arg(long)]
        jobs: Option<usize>,
        /// Redo runs that are already complete (local backend)
        #[arg(long)]
        force: bool,
        /// Redo complete runs trained by another trajectory version (local backend)
        #[arg(long)]
        rerun_stale: bool,
        /// Output folder (default: reports/<sweep name>/); for Slurm, on a filesystem the nodes share
        #[arg(long)]
        out: Option<PathBuf>,
        /// Where runs train: this machine, or one Slurm job array
        #[arg(long, value_enum, default_value = "local")]
        backend: Backend,
        /// Slurm: the partition
        #[arg(long, help_heading = "Slurm backend")]
        partition: Option<String>,
        /// Slurm: time limit per run (e.g. 30, 2:00:00, 1-0)
        #[arg(long, help_heading = "Slurm backend")]
        time: Option<String>,
        /// Slurm: CPUs per run (a run trains on one of them)
        #[arg(long, default_value_t = 1, help_heading = "Slurm backend")]
        cpus_per_task: usize,
        /// Slurm: memory per run (e.g. 2G)
        #[arg(long, help_heading = "Slurm backend")]
        mem: Option<String>,
        /// Slurm: at most K runs at once (the array's %K)
        #[arg(long, value_name = "K", help_heading = "Slurm backend")]
        max_parallel: Option<usize>,
        /// Slurm: one more sbatch option (repeatable), e.g. --sbatch-arg=--account=lab
        #[arg(long, value_name = "ARG", allow_hyphen_values = true, help_heading = "Slurm backend")]
        sbatch_arg: Vec<String>,
        /// Slurm: submit, print the job id and return
        #[arg(long, help_heading = "Slurm backend")]
        no_wait: bool,
        /// Slurm: write and print the sbatch script(s), submit nothing
        #[arg(long, help_heading = "Slurm backend")]
        dry_run: bool,
        /// Slurm: seconds before the time limit at which a task checkpoints and requeues itself
        #[arg(long, value_name = "SECONDS", default_value_t = rlsweep::slurm::SIGNAL_BEFORE, help_heading = "Slurm backend")]
        signal_before: u32,
        /// Slurm: largest array index + 1 (default: the cluster's MaxArraySize)
        #[arg(long, value_name = "N", help_heading = "Slurm backend")]
        max_array_size: Option<usize>,
    },
    /// Train one run, from a RunSpec (YAML or JSON) or one run of a sweep file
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
    /// Draw a run's first test episode as its pictures: one PNG per step and an animated PNG
    ///
    /// The environment's picture as gymnasium renders it, at the observation size (a pixel
    /// run's: what its agent sees, one per agent step); the agent acting is the run's, as
    /// initialised (untrained).
    Frames {
        /// A RunSpec (.yaml or .json)
        spec: PathBuf,
        /// Output folder (default: frames/ beside the spec)
        #[arg(long)]
        out: Option<PathBuf>,
        /// Picture size in pixels, WIDTHxHEIGHT (a pixel run's are its observations' size)
        #[arg(long, default_value = "64x64", value_parser = size)]
        size: (usize, usize),
        /// At most this many steps (default: the episode's length)
        #[arg(long)]
        steps: Option<usize>,
    },
    /// Aggregate stored runs into summary CSVs, figures and index.html
    Report {
        /// A sweep output folder
        dir: PathBuf,
    },
    /// Regression check of final returns against a committed baseline (exit 1 on a regression)
    ///
    /// Per configuration (matched by its grid values): identical when run ids and final
    /// returns are equal to the last bit; otherwise regressed when a one-sided Welch's t-test
    /// says the new mean is lower at level --alpha and the drop exceeds
    /// max(--margin-rel · |baseline mean|, --margin-sigma · baseline σ); improved symmetrically;
    /// else consistent. Prints a table and writes check.json into DIR.
    Check {
        /// A sweep output folder
        dir: PathBuf,
        /// The baseline (JSON) to compare with
        #[arg(long, required_unless_present = "write_baseline", conflicts_with = "write_baseline")]
        baseline: Option<PathBuf>,
        /// Instead of checking, write (or overwrite) this baseline from DIR. Refused (exit 2)
        /// when a configuration's minimum detectable drop exceeds 15% of its learning span
        #[arg(long, value_name = "FILE")]
        write_baseline: Option<PathBuf>,
        /// With --write-baseline: write it even when it is too weak to gate on
        #[arg(long, requires = "write_baseline")]
        force: bool,
        /// Level of the one-sided Welch's t-test, in (0, 1)
        #[arg(long, default_value_t = 0.01, value_parser = unit_interval)]
        alpha: f64,
        /// Margin a change must exceed, as a fraction of |baseline mean|
        #[arg(long, default_value_t = 0.05, value_parser = non_negative)]
        margin_rel: f64,
        /// Margin a change must exceed, in baseline standard deviations
        #[arg(long, default_value_t = 0.25, value_parser = non_negative)]
        margin_sigma: f64,
    },
    /// Compare searches (or sweeps of one configuration) on their held-out seeds, paired by seed
    Compare {
        /// Search folders, or sweep folders of one configuration
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// The folder every other is paired against, seed by seed
        #[arg(long)]
        against: PathBuf,
        /// Also write comparison.md and comparison.csv in this folder
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Re-run a sample of the stored runs and compare their CSVs' hashes (exit 1 if any differs)
    Verify {
        /// A sweep output folder
        dir: PathBuf,
        /// How many complete runs to re-run: a count, or `all`
        #[arg(long, default_value = "2")]
        sample: rlsweep::verify::Sample,
        /// Seed of the generator that picks the sample
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Re-run only each run's first N episodes and compare those rows (program runs: whole)
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
        episodes: Option<u64>,
    },
    /// Done / running / failed / to-do runs of a sweep folder
    Status {
        /// A sweep output folder
        dir: PathBuf,
    },
}

fn unit_interval(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x > 0.0 && x < 1.0 => Ok(x),
        _ => Err(format!("`{s}` is not a number strictly between 0 and 1")),
    }
}

fn size(s: &str) -> Result<(usize, usize), String> {
    let parsed = s.split_once('x').and_then(|(w, h)| Some((w.parse().ok()?, h.parse().ok()?)));
    match parsed {
        Some((w, h)) if (1..=4096).contains(&w) && (1..=4096).contains(&h) => Ok((w, h)),
        _ => Err(format!("`{s}` is not WIDTHxHEIGHT with each from 1 to 4096, e.g. 64x64")),
    }
}

fn non_negative(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x >= 0.0 && x.is_finite() => Ok(x),
        _ => Err(format!("`{s}` is not a non-negative number")),
    }
}

fn main() -> ExitCode {
    // First: a stop request (e.g. Slurm's time-limit warning) from here on is heard.
    rlsweep::signals::install();
    let cli = Cli::parse();
    if matches!(cli.command, Command::Plan { .. } | Command::Status { .. }) {
        rlsweep::signals::quiet_on_closed_pipe();
    }
    rlsweep::runtime::init();
    match rlsweep::runtime::check_kernel().and_then(|_| dispatch(cli.command)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("rlsweep: error: {err}");
            ExitCode::from(err.exit_code())
        }
    }
}

fn dispatch(command: Command) -> Result<(), Error> {
    match command {
        Command::Run { spec, run, out, force } => {
            let dir = match run {
                None => commands::run(&spec, out.as_deref(), force)?,
                Some(id) => commands::run_from_plan(&spec, &id, out.as_deref(), force)?,
            };
            println!("{}", dir.display());
        }
        Command::Plan { sweep, out } => commands::plan(&sweep, out.as_deref())?,
        Command::Compare { dirs, against, out } => commands::compare(&dirs, &against, out.as_deref())?,
        Command::Frames { spec, out, size, steps } => commands::frames(&spec, out.as_deref(), size, steps)?,
        Command::Sweep { sweep, jobs, force, rerun_stale, out, backend: Backend::Local, .. } => {
            commands::sweep(&sweep, out.as_deref(), jobs, force, rerun_stale)?;
        }
        Command::Sweep {
            sweep,
            out,
            backend: Backend::Slurm,
            partition,
            time,
            cpus_per_task,
            mem,
            max_parallel,
            sbatch_arg,
            no_wait,
            dry_run,
            signal_before,
            max_array_size,
            ..
        } => {
            let options = rlsweep::slurm::Options {
                partition,
                time,
                cpus_per_task,
                mem,
                max_parallel,
                sbatch_args: sbatch_arg,
                no_wait,
                dry_run,
                signal_before,
                max_array_size,
            };
            commands::sweep_slurm(&sweep, out.as_deref(), &options)?;
        }
        Command::Status { dir } => commands::status(&dir)?,
        Command::Report { dir } => println!("{}", commands::report(&dir)?.display()),
        Command::Check { dir, baseline, write_baseline, force, alpha, margin_rel, margin_sigma } => {
            let options = rlsweep::check::Options { alpha, margin_rel, margin_sigma };
            match write_baseline {
                Some(path) => commands::write_baseline(&dir, &path, &options, force)?,
                // clap requires --baseline when --write-baseline is absent.
                None => commands::check(&dir, &baseline.unwrap_or_default(), &options)?,
            }
        }
        Command::Verify { dir, sample, seed, episodes } => {
            commands::verify(&dir, sample, seed, episodes.map(|n| n as usize))?
        }
    }
    Ok(())
}
