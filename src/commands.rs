//! What each subcommand does, called by `main.rs` after parsing.

use crate::exec;
use crate::search::plan::Role;
use crate::spec::short_id;
use crate::spec::sweep::{load_sweep, parse_sweep, PlannedRun, Sweep};
use crate::spec::{self, RunSpec};
use crate::store::{self, RunState};
use crate::stored_run::Trained;
use crate::train::Progress;
use crate::Error;
use std::path::{Path, PathBuf};

/// Default output folder of `rlsweep run`.
pub const DEFAULT_RUN_OUT: &str = "reports/runs";

/// `rlsweep frames SPEC [--out DIR] [--size WxH] [--steps N]`: writes the
/// pictures of the run's first test episode (see [`crate::frames`]) into `out`
/// (default: `frames/` beside the spec) and prints what it wrote.
pub fn frames(spec_path: &Path, out: Option<&Path>, size: (usize, usize), steps: Option<usize>) -> Result<(), Error> {
    let spec = spec::load_run_spec(spec_path)?;
    if spec.program.is_some() {
        let problem = format!("{}: a program run has no built-in environment to draw", spec_path.display());
        return Err(Error::InvalidSpec { path: spec_path.to_owned(), problems: vec![problem] });
    }
    let out = out.map_or_else(|| spec_path.parent().unwrap_or(Path::new(".")).join("frames"), Path::to_owned);
    let written =
        crate::frames::write_test_episode(&spec, &out, size.0, size.1, steps.unwrap_or(spec.episode_max_len))?;
    let (width, height) = spec.pixel_settings().map_or(size, |p| (p.size, p.size));
    println!(
        "rlsweep: {} frames of {} at {}x{} in {} ({}: all of them, animated)",
        written.frames.len(),
        spec.env,
        width,
        height,
        out.display(),
        written.animation.display()
    );
    Ok(())
}

/// `rlsweep run SPEC [--out DIR] [--force]`: trains the run of a RunSpec file
/// (JSON or YAML) into `<out>/runs/<id>/`. A run already complete there is not
/// redone unless `force`. Returns the run folder; a run that fails is written
/// and reported as [`Error::RunFailed`].
pub fn run(spec_path: &Path, out: Option<&Path>, force: bool) -> Result<PathBuf, Error> {
    let spec = spec::load_run_spec(spec_path)?;
    let out = out.map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from(DEFAULT_RUN_OUT));
    let id = spec::run_id(&spec);
    if !force && store::is_complete(&out, &id) {
        eprintln!("rlsweep: run {id} is already complete in {} (use --force to redo it)", out.display());
        return Ok(store::run_dir(&out, &id));
    }
    let (replay, algorithm) = spec.method();
    eprintln!("rlsweep: run {id}: {algorithm} {replay} {} seed {}", spec.env_name(), spec.seed);
    train_and_store(&spec, &out, store::Existing::from_force(force), print_progress)
}

/// Trains `spec` and writes its folder under `out`; failures are written too.
/// Resumes from the run's checkpoint there; a signal stops it at the end of
/// the current episode with a checkpoint ([`Error::Stopped`]), and SIGUSR1 in
/// a task of rlsweep's Slurm script also requeues the task.
pub fn train_and_store(
    spec: &RunSpec,
    out: &Path,
    existing: store::Existing,
    progress: impl FnMut(Progress),
) -> Result<PathBuf, Error> {
    train_and_keep(spec, out, existing, false, progress)
}

/// [`train_and_store`]; with `keep_checkpoint`, the checkpoint written after
/// the last episode is kept for a longer run to continue from (a search's rung).
fn train_and_keep(
    spec: &RunSpec,
    out: &Path,
    existing: store::Existing,
    keep_checkpoint: bool,
    progress: impl FnMut(Progress),
) -> Result<PathBuf, Error> {
    let id = spec::run_id(spec);
    crate::signals::install();
    let started = |resumed: Option<usize>| {
        if let Some(episode) = resumed {
            eprintln!("rlsweep: resuming run {id} after episode {episode}");
        }
    };
    match crate::stored_run::train(spec, out, existing, keep_checkpoint, started, progress)? {
        Trained::Written { dir, failure: None, .. } => Ok(dir),
        Trained::Written { dir, failure: Some(reason), .. } => Err(Error::RunFailed { id, reason, dir }),
        Trained::Busy(owner) => Err(Error::RunBusy { id, owner }),
        Trained::Stopped { episode, checkpoint } => {
            if let Some(path) = &checkpoint {
                eprintln!("rlsweep: stopped after episode {episode}; checkpoint {}", path.display());
                if crate::signals::warned_of_time_limit() {
                    crate::slurm::requeue_this_task();
                }
            }
            Err(Error::Stopped { done: 0, checkpointed: usize::from(checkpoint.is_some()) })
        }
    }
}

fn print_progress(p: Progress) {
    let of = if p.episodes > 0 { format!("/{}", p.episodes) } else { String::new() };
    match p.test_mean {
        Some(test) => {
            eprintln!("episode {:>4}{of}  return {:>10.2}  test mean {:>10.2}", p.episode, p.last_return, test)
        }
        // A program run reports what it has logged every few seconds.
        None if p.episodes == 0 => eprintln!("episode {:>4}  return {:>10.2}", p.episode, p.last_return),
        None => {}
    }
}

/// The default output folder of a sweep: `reports/<name>`.
pub fn default_sweep_out(sweep: &Sweep) -> PathBuf {
    PathBuf::from("reports").join(&sweep.name)
}

/// `rlsweep plan FILE [--out DIR]`: prints every run (id, configuration,
/// seed, state in the output folder) and the totals.
pub fn plan(sweep_path: &Path, out: Option<&Path>) -> Result<(), Error> {
    let sweep = load_sweep(sweep_path)?;
    let out = out.map(Path::to_path_buf).unwrap_or_else(|| default_sweep_out(&sweep));
    let configs: std::collections::BTreeSet<&str> = sweep.runs.iter().map(|r| r.config_key.as_str()).collect();
    println!("sweep {}: {} runs ({} configurations) in {}", sweep.name, sweep.runs.len(), configs.len(), out.display());
    print_states(&sweep, &out);
    Ok(())
}

/// `rlsweep status DIR`: the state of every planned run of a sweep folder.
pub fn status(out: &Path) -> Result<(), Error> {
    let sweep = store::read_plan(out)?;
    println!("sweep {} in {}", sweep.name, out.display());
    print_states(&sweep, out);
    if let Some(record) = crate::search::driver::read(out) {
        print_search(&record, sweep.search.as_ref().map_or("episodes", |p| p.unit()));
    }
    Ok(())
}

fn print_states(sweep: &Sweep, out: &Path) {
    let width = sweep.runs.iter().map(|r| r.config.len()).max().unwrap_or(0).max("configuration".len());
    println!("{:<12}  {:<width$}  {:>6}  state", "id", "configuration", "seed");
    let mut counts = [0usize; 6];
    for run in &sweep.runs {
        let state = store::run_state(out, &run.id);
        // A search's promoted run handed its shorter self's last checkpoint has not started yet.
        let handed_over = match (&state, run.role, &sweep.search) {
            (RunState::Abandoned { checkpoint: Some(e) }, Some(Role::Rung { rung: r @ 1.. }), Some(plan)) => {
                plan.rungs()[r - 1] == *e
            }
            _ => false,
        };
        let (i, name) = match state {
            _ if handed_over => (3, "todo"),
            RunState::Done(_) => (0, "done"),
            RunState::Failed(_) => (1, "failed"),
            RunState::Running => (2, "running"),
            RunState::Todo => (3, "todo"),
            RunState::Corrupt(_) => (4, "corrupt"),
            RunState::Abandoned { .. } => (5, "abandoned"),
        };
        counts[i] += 1;
        let reason = match &state {
            RunState::Failed(info) => info.reason.as_ref().map(|r| format!(" ({r})")),
            RunState::Corrupt(reason) => Some(format!(" ({reason})")),
            RunState::Abandoned { checkpoint: Some(episode) } if handed_over => {
                Some(format!(" (continues its shorter run from episode {episode})"))
            }
            RunState::Abandoned { checkpoint: Some(episode) } => {
                Some(format!(" (checkpoint after episode {episode}: the next sweep resumes it)"))
            }
            RunState::Abandoned { checkpoint: None } => Some(" (no checkpoint: the next sweep restarts it)".into()),
            RunState::Done(_) => store::stale(out, &run.id).map(|v| {
                format!(
                    " (trajectory version {v}, this rlsweep computes {}: --rerun-stale redoes it)",
                    spec::TRAJECTORY_VERSION
                )
            }),
            _ => None,
        };
        println!(
            "{:<12}  {:<width$}  {:>6}  {name}{}",
            short_id(&run.id),
            run.config,
            run.seed,
            reason.unwrap_or_default()
        );
    }
    println!(
        "total: {} runs — {} done, {} failed, {} running, {} to do{}{}",
        sweep.runs.len(),
        counts[0],
        counts[1],
        counts[2],
        counts[3],
        if counts[5] > 0 { format!(", {} abandoned", counts[5]) } else { String::new() },
        if counts[4] > 0 { format!(", {} corrupt", counts[4]) } else { String::new() }
    );
}

/// `rlsweep sweep FILE [--jobs N] [--force] [--rerun-stale] [--out DIR]`: runs
/// what is missing, writes the report, then prints the output folder on stdout
/// (unless stopped: an interrupted sweep is reported by the next one).
pub fn sweep(
    sweep_path: &Path,
    out: Option<&Path>,
    jobs: Option<usize>,
    force: bool,
    rerun_stale: bool,
) -> Result<(), Error> {
    let source = std::fs::read_to_string(sweep_path)
        .map_err(|source| Error::ReadInput { path: sweep_path.to_owned(), source })?;
    let sweep = parse_sweep(&source, sweep_path)?;
    let out = out.map(Path::to_path_buf).unwrap_or_else(|| default_sweep_out(&sweep));
    let options = exec::Options { jobs: jobs.unwrap_or_else(exec::default_jobs), force, rerun_stale };
    if sweep.search.is_some() {
        return search(&sweep, &source, sweep_path, &out, &options);
    }
    eprintln!(
        "rlsweep: sweep {}: {} runs into {} ({} jobs)",
        sweep.name,
        sweep.runs.len(),
        out.display(),
        options.jobs
    );
    let summary = exec::run_sweep(&sweep, &source, &out, &options)?;
    if let Some((_, version)) = summary.stale.first() {
        eprintln!(
            "rlsweep: {} complete run(s) were trained by trajectory version {version}, this rlsweep computes {}: \
             kept as they are (their bytes may differ from a re-run); --rerun-stale redoes them",
            summary.stale.len(),
            spec::TRAJECTORY_VERSION
        );
    }
    eprintln!(
        "rlsweep: {} run(s) completed now, {} already complete, {} failed; {:.1} s wall, {:.1} s of training",
        summary.completed,
        summary.skipped,
        summary.failed.len(),
        summary.wall_seconds,
        summary.run_seconds
    );
    if summary.interrupted {
        return Err(Error::Stopped { done: summary.completed, checkpointed: summary.checkpointed });
    }
    // The report is written even when runs failed: it lists them.
    let reported = report(&out);
    println!("{}", out.display());
    if !summary.failed.is_empty() {
        let failed = summary
            .failed
            .iter()
            .map(|(r, reason)| format!("  {}  {} seed {}: {reason}", short_id(&r.id), r.config, r.seed))
            .collect();
        return Err(Error::RunsFailed { failed });
    }
    reported.map(|_| ())
}

/// A sweep file with a `search:` section: the search, rung by rung, then the
/// report; failed runs are the search's to judge (their configurations stop).
fn search(sweep: &Sweep, source: &str, path: &Path, out: &Path, options: &exec::Options) -> Result<(), Error> {
    let plan = sweep.search.as_ref().expect("a search");
    let ladder = match &plan.pbt {
        Some(p) => format!("PBT generations of {} to {}", p.interval, plan.schedule.max_episodes),
        None => format!("rungs of {:?}", plan.rungs()),
    };
    eprintln!(
        "rlsweep: search {}: {} configurations × {} tuning seeds, {ladder} {}, then the best {} on {} \
         held-out seeds, into {} ({} jobs)",
        sweep.name,
        plan.configs.len(),
        plan.tuning_seeds.len(),
        plan.unit(),
        plan.top,
        plan.final_seeds.len(),
        out.display(),
        options.jobs
    );
    let outcome = crate::search::driver::run(sweep, source, path, out, options)?;
    let s = &outcome.summary;
    eprintln!(
        "rlsweep: {} run(s) completed now, {} failed; {:.1} s wall, {:.1} s of training",
        s.completed,
        s.failed.len(),
        s.wall_seconds,
        s.run_seconds
    );
    for (r, reason) in &s.failed {
        eprintln!("rlsweep:   failed {}  {} seed {}: {reason}", short_id(&r.id), r.config, r.seed);
    }
    print_search(&outcome.record, plan.unit());
    report(out)?;
    println!("{}", out.display());
    Ok(())
}

/// The rungs (or PBT's generations) of a search record, its choice and its budget.
fn print_search(record: &crate::search::driver::Record, unit: &str) {
    for g in &record.generations {
        let best = crate::search::pbt::best(g);
        let copies: Vec<String> =
            g.members.iter().filter_map(|m| Some(format!("m{} ← m{}", m.member, m.parent?))).collect();
        println!(
            "generation to episode {}: best m{} ({}){}",
            g.episodes,
            best.map_or(0, |b| b.member),
            best.and_then(|b| b.score.as_ref()).map_or("—".to_owned(), |e| format!("{:.1}", e.value)),
            if copies.is_empty() { String::new() } else { format!("; copied: {}", copies.join(", ")) }
        );
    }
    for rung in &record.rungs {
        let noisy = rung.decisions.iter().filter(|d| d.decision.within_noise).count();
        println!(
            "{}rung {} ({} {unit}): {} scored, {} unscored; keeps {}{}",
            if record.rungs.iter().any(|r| r.round > 0) { format!("round {}, ", rung.round) } else { String::new() },
            rung.rung,
            rung.episodes,
            rung.decisions.len(),
            rung.unscored.len(),
            rung.keep,
            if noisy > 0 { format!(" ({noisy} decision(s) within noise)") } else { String::new() }
        );
        for d in rung.decisions.iter().take(rung.keep.max(3)) {
            let e = &d.decision.estimate;
            let mark = if d.decision.promoted { "+" } else { " " };
            let (lo, hi, range) = crate::search::halving::shown_bounds(e, &d.decision.scores);
            let what = if range { "range " } else { "" };
            println!("  {mark} {:>3}. {:>9.1} {what}[{lo:.1}, {hi:.1}]  {}", d.decision.rank, e.value, d.label);
        }
    }
    let b = &record.budget;
    if !record.chosen.is_empty() {
        println!(
            "tuning: {} episodes, {} env steps, {:.0} s of training ({:.1}% of the {} env steps of the same space as a \
             grid at the largest budget); held-out: {} episodes on seeds {:?}",
            b.tuning_episodes,
            b.tuning_env_steps,
            b.tuning_cpu_s,
            100.0 * b.tuning_env_steps as f64 / b.grid_env_steps.max(1) as f64,
            b.grid_env_steps,
            b.final_episodes,
            record.final_seeds
        );
    }
}

/// `rlsweep sweep FILE --backend slurm …`: submits the missing runs as one job
/// array, follows it (unless `--no-wait` or `--dry-run`), then reports.
/// Prints the output folder (or, with `--no-wait`, the job id) on stdout.
pub fn sweep_slurm(sweep_path: &Path, out: Option<&Path>, options: &crate::slurm::Options) -> Result<(), Error> {
    let source = std::fs::read_to_string(sweep_path)
        .map_err(|source| Error::ReadInput { path: sweep_path.to_owned(), source })?;
    let sweep = parse_sweep(&source, sweep_path)?;
    let out = out.map(Path::to_path_buf).unwrap_or_else(|| default_sweep_out(&sweep));
    if sweep.search.is_some() {
        return search_slurm(&sweep, &source, sweep_path, &out, options);
    }
    match crate::slurm::sweep(&sweep, &source, &out, options)? {
        crate::slurm::Submitted::DryRun(paths) => {
            let paths: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
            eprintln!("rlsweep: dry run: the script(s) {} (nothing submitted)", paths.join(", "));
            return Ok(());
        }
        crate::slurm::Submitted::Job { ids, followed: false, .. } => {
            println!("{}", ids.join(","));
            return Ok(());
        }
        crate::slurm::Submitted::NothingToDo => {
            eprintln!("rlsweep: every run of {} is complete in {}", sweep.name, out.display());
        }
        crate::slurm::Submitted::Job { .. } => {}
    }
    report(&out)?;
    println!("{}", out.display());
    let incomplete = crate::slurm::incomplete(&sweep, &out);
    if !incomplete.is_empty() {
        return Err(Error::RunsFailed { failed: incomplete });
    }
    Ok(())
}

/// A search through Slurm: each rung's missing runs as one job array, which
/// this process follows before it decides the next rung (so it must wait:
/// run it where it may live as long as the search, such as a job of its own).
fn search_slurm(
    sweep: &Sweep,
    source: &str,
    path: &Path,
    out: &Path,
    options: &crate::slurm::Options,
) -> Result<(), Error> {
    if options.no_wait {
        return Err(Error::Slurm {
            message: "a search decides each rung from the one before, so it follows its job arrays: drop --no-wait \
                      (and run the search itself where it may live as long as it does, e.g. in a job or tmux)"
                .into(),
        });
    }
    if options.dry_run {
        // The first rung's array, as it would be submitted.
        return match crate::slurm::sweep(sweep, source, out, options)? {
            crate::slurm::Submitted::DryRun(_) | crate::slurm::Submitted::NothingToDo => Ok(()),
            crate::slurm::Submitted::Job { .. } => unreachable!("a dry run submits nothing"),
        };
    }
    let mut failed = Vec::new();
    let mut extend = |points: &[Vec<f64>]| crate::spec::sweep::parse_with_proposals(source, path, points);
    let record = crate::search::driver::run_with(sweep, out, &mut extend, &mut |now| {
        crate::slurm::sweep(now, source, out, options)?;
        failed = crate::slurm::incomplete(now, out);
        Ok(())
    })?;
    for line in &failed {
        eprintln!("rlsweep:   {line}");
    }
    print_search(&record, sweep.search.as_ref().map_or("episodes", |p| p.unit()));
    report(out)?;
    println!("{}", out.display());
    Ok(())
}

/// `rlsweep run SWEEP.yaml|plan.json --run ID [--out DIR]`: trains one run
/// of a sweep (by id or unique id prefix) into the sweep's output folder.
pub fn run_from_plan(path: &Path, id: &str, out: Option<&Path>, force: bool) -> Result<PathBuf, Error> {
    let is_json = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("json"));
    let sweep = if is_json {
        let dir = path.parent().unwrap_or(Path::new("."));
        store::read_plan(dir)?
    } else {
        load_sweep(path)?
    };
    let matches: Vec<&PlannedRun> = sweep.runs.iter().filter(|r| r.id.starts_with(id)).collect();
    let run = match matches.as_slice() {
        [run] => *run,
        [] => return Err(Error::UnknownRun { path: path.to_owned(), given: id.to_owned(), ambiguous: false }),
        _ => return Err(Error::UnknownRun { path: path.to_owned(), given: id.to_owned(), ambiguous: true }),
    };
    let out = match out {
        Some(out) => out.to_path_buf(),
        None if is_json => path.parent().unwrap_or(Path::new(".")).to_path_buf(),
        None => default_sweep_out(&sweep),
    };
    if !force && store::is_complete(&out, &run.id) {
        eprintln!("rlsweep: run {} is already complete in {}", run.id, out.display());
        return Ok(store::run_dir(&out, &run.id));
    }
    eprintln!("rlsweep: run {}: {} seed {}", run.id, run.config, run.seed);
    train_and_keep(&run.spec, &out, store::Existing::from_force(force), run.keep_checkpoint, print_progress)
}

/// `rlsweep report DIR`: summary CSVs, figures, index.html and manifest.json.
/// Corrupt runs are left out and listed ([`Error::Corrupt`], after writing).
pub fn report(dir: &Path) -> Result<PathBuf, Error> {
    let written = crate::report::report(dir)?;
    eprintln!(
        "rlsweep: report of {} complete runs, {} figures: {}",
        written.runs,
        written.figures,
        written.index.display()
    );
    failing(None, written.corrupt)?;
    Ok(written.index)
}

/// `rlsweep check DIR --baseline FILE`: prints the check's table and writes
/// check.json; regressions, then corrupt runs, are errors (exit 1).
pub fn check(dir: &Path, baseline: &Path, options: &crate::check::Options) -> Result<(), Error> {
    let report = crate::check::check(dir, baseline, options)?;
    print!("{}", crate::check::table(&report));
    let regressed = (report.regressed > 0).then_some(Error::Regressed { configs: report.regressed });
    failing(regressed, report.corrupt)
}

/// The command's result: `primary` as the error (after printing the corrupt
/// runs, if any), else the corrupt runs as the error, else success.
fn failing(primary: Option<Error>, corrupt: Vec<String>) -> Result<(), Error> {
    let corrupt = (!corrupt.is_empty()).then_some(Error::Corrupt { runs: corrupt });
    match (primary, corrupt) {
        (Some(primary), Some(corrupt)) => {
            eprintln!("rlsweep: error: {corrupt}");
            Err(primary)
        }
        (Some(e), None) | (None, Some(e)) => Err(e),
        (None, None) => Ok(()),
    }
}

/// `rlsweep check DIR --write-baseline FILE [--force]`: writes the folder's
/// baseline, refusing one too weak to gate on unless `force`.
pub fn write_baseline(dir: &Path, path: &Path, options: &crate::check::Options, force: bool) -> Result<(), Error> {
    let baseline = crate::check::baseline::write(dir, path, options, force)?;
    let runs: usize = baseline.configs.values().map(|c| c.n + c.failed_runs.len()).sum();
    eprintln!("rlsweep: baseline of {} configurations, {runs} runs: {}", baseline.configs.len(), path.display());
    for (label, c) in &baseline.configs {
        let share = match (c.min_detectable_drop, c.learning_span) {
            (Some(d), Some(span)) if span > 0.0 => {
                format!("{d:.1} = {:.0}% of its learning span {span:.1}", 100.0 * d / span)
            }
            (Some(d), _) => format!("{d:.1}"),
            _ => "—".to_owned(),
        };
        eprintln!("rlsweep:   {label}: minimum detectable drop {share}");
    }
    Ok(())
}

/// `rlsweep compare DIR... --against DIR [--out DIR]`: prints the held-out
/// comparison's table (Markdown); with `out`, writes it and its CSV there.
pub fn compare(dirs: &[PathBuf], against: &Path, out: Option<&Path>) -> Result<(), Error> {
    print!("{}", crate::compare::compare(dirs, against, out)?);
    Ok(())
}

/// `rlsweep verify DIR [--sample K|all] [--seed S]`: re-runs a sample of the
/// folder's complete runs; differing (or corrupt) runs are errors (exit 1).
pub fn verify(dir: &Path, sample: crate::verify::Sample, seed: u64, episodes: Option<usize>) -> Result<(), Error> {
    let v = crate::verify::verify(dir, sample, seed, episodes)?;
    for (run, outcome) in &v.runs {
        println!("{}", crate::verify::describe(run, outcome));
    }
    use crate::verify::Outcome;
    let count = |f: fn(&Outcome) -> bool| v.runs.iter().filter(|(_, o)| f(o)).count();
    let differs = count(|o| matches!(o, Outcome::Differs { .. }));
    let other_numerics = count(|o| matches!(o, Outcome::OtherNumerics { .. }));
    println!("{} of {} re-run(s) reproduced", count(|o| *o == Outcome::Reproduced), v.runs.len());
    if other_numerics > 0 {
        println!(
            "{other_numerics} re-run(s) could not be compared: trained with another numerics version (not counted as failures)"
        );
    }
    failing((differs > 0).then_some(Error::NotReproduced { runs: differs }), v.corrupt)
}
