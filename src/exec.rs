//! The local executor: runs the incomplete runs of a sweep on a rayon pool,
//! one libtorch thread per run, with progress, failure isolation and Ctrl-C.
//!
//! Each worker takes the next run in plan order. A run that fails — diverges,
//! or panics — is written with status `failed` and its reason; the others go
//! on. Ctrl-C (or SIGTERM, SIGUSR1) stops the workers at the end of their
//! current episode and checkpoints the runs in flight; the next start resumes
//! them there. Because run folders appear only by an atomic rename, a killed
//! sweep loses at most the episodes since its runs' last checkpoints, and
//! running it again does only what is missing. The sweep holds the folder's
//! lock: a second sweep on it is refused while the first lives.

use crate::signals;
use crate::spec::short_id;
use crate::spec::sweep::{PlannedRun, Sweep};
use crate::store;
use crate::stored_run::{self, Trained};
use crate::train::Progress;
use crate::Error;
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// How to run a sweep.
#[derive(Debug, Clone)]
pub struct Options {
    /// Runs trained in parallel.
    pub jobs: usize,
    /// Redo runs that are already complete.
    pub force: bool,
    /// Redo complete runs made by another trajectory version.
    pub rerun_stale: bool,
}

/// What a sweep did.
#[derive(Debug, Clone, Default)]
pub struct Summary {
    /// Runs in the plan.
    pub total: usize,
    /// Runs already complete before this start (not redone).
    pub skipped: usize,
    /// Runs completed now.
    pub completed: usize,
    /// Runs that failed now: (run, reason).
    pub failed: Vec<(PlannedRun, String)>,
    /// Runs stopped by a signal and checkpointed.
    pub checkpointed: usize,
    /// Complete runs made by another trajectory version, kept (not `--rerun-stale`).
    pub stale: Vec<(String, u32)>,
    /// Sum of the wall-clock durations of the runs trained now, in seconds.
    pub run_seconds: f64,
    /// Wall-clock time of the whole sweep, in seconds.
    pub wall_seconds: f64,
    /// Whether a signal cut the sweep short.
    pub interrupted: bool,
}

/// Refuses a sweep whose `jobs` largest pixel runs together need more memory than the machine has.
fn fits_in_memory(sweep: &Sweep, jobs: usize) -> Result<(), Error> {
    let mut needs: Vec<u64> = sweep.runs.iter().map(|r| r.spec.pixel_memory_bytes()).filter(|&b| b > 0).collect();
    needs.sort_unstable_by(|a, b| b.cmp(a));
    let jobs = jobs.clamp(1, needs.len().max(1));
    let needed: u64 = needs.iter().take(jobs).sum();
    match crate::runtime::memory_bytes() {
        Some(available) if needed > available => {
            Err(Error::TooMuchMemory { sweep: sweep.name.clone(), jobs, needed, available })
        }
        _ => Ok(()),
    }
}

/// The number of cores, the default for `--jobs`.
pub fn default_jobs() -> usize {
    std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
}

/// Writes the plan into `out` and trains every run that is not complete there.
pub fn run_sweep(sweep: &Sweep, source: &str, out: &Path, options: &Options) -> Result<Summary, Error> {
    fits_in_memory(sweep, options.jobs)?;
    let _lock = store::lock_sweep(out)?;
    store::prepare_sweep_dir(out, sweep, source)?;
    // One look at each stored run (its hashes are checked): complete? of another trajectory version?
    let mut stale: Vec<(String, u32)> = Vec::new();
    let mut todo: Vec<&PlannedRun> = Vec::new();
    for run in &sweep.runs {
        let (complete, version) = match store::stored(out, &run.id) {
            store::RunState::Done(info) => {
                (true, Some(info.versions.trajectory).filter(|&v| v != crate::spec::TRAJECTORY_VERSION))
            }
            _ => (false, None),
        };
        if let Some(v) = version {
            stale.push((run.id.clone(), v));
        }
        if options.force || !complete || (options.rerun_stale && version.is_some()) {
            todo.push(run);
        }
    }
    let mut summary = Summary {
        total: sweep.runs.len(),
        skipped: sweep.runs.len() - todo.len(),
        stale: if options.rerun_stale { Vec::new() } else { stale },
        ..Summary::default()
    };
    if todo.is_empty() {
        return Ok(summary);
    }
    signals::install();

    let jobs = options.jobs.clamp(1, todo.len());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .thread_name(|i| format!("rlsweep-worker-{i}"))
        .build()
        .map_err(|e| Error::Io { path: out.to_owned(), source: std::io::Error::other(e) })?;
    let work: u64 = todo.iter().map(|r| RunWork::of(&r.spec).through(r.spec.episodes)).sum();
    let display = Display::new(jobs, todo.len(), work, summary.skipped);
    let next = AtomicUsize::new(0);
    let outcomes = Mutex::new(Vec::new());
    let started = Instant::now();
    pool.scope(|scope| {
        for worker in 0..jobs {
            let (todo, next, outcomes, display) = (&todo, &next, &outcomes, &display);
            scope.spawn(move |_| loop {
                if signals::stop_requested() {
                    break;
                }
                let Some(run) = todo.get(next.fetch_add(1, Ordering::SeqCst)) else {
                    break;
                };
                let replace = options.force || options.rerun_stale;
                let outcome = run_one(run, out, store::Existing::from_force(replace), worker, display);
                display.finished(worker, run, &outcome);
                outcomes.lock().expect("no worker panics while holding the lock").push(((*run).clone(), outcome));
            });
        }
    });
    display.clear();
    summary.wall_seconds = started.elapsed().as_secs_f64();
    for (run, outcome) in outcomes.into_inner().expect("workers are done") {
        match outcome {
            Outcome::Completed { seconds } => {
                summary.completed += 1;
                summary.run_seconds += seconds;
            }
            Outcome::Failed { seconds, reason } => {
                summary.run_seconds += seconds;
                summary.failed.push((run, reason));
            }
            Outcome::Stopped { checkpointed } => {
                summary.interrupted = true;
                summary.checkpointed += usize::from(checkpointed);
            }
            Outcome::Busy(_) => summary.skipped += 1,
            Outcome::Error(err) => summary.failed.push((run, err)),
        }
    }
    summary.interrupted |= signals::stop_requested();
    summary.failed.sort_by_key(|(run, _)| sweep.runs.iter().position(|r| r.id == run.id));
    Ok(summary)
}

/// How one run ended.
#[derive(Debug)]
enum Outcome {
    Completed {
        seconds: f64,
    },
    Failed {
        seconds: f64,
        reason: String,
    },
    /// Stopped by a signal at an episode boundary (and checkpointed there,
    /// unless the checkpoint could not be written).
    Stopped {
        checkpointed: bool,
    },
    /// Another process trains it (its lock holder).
    Busy(String),
    /// The run could not even be recorded (e.g. the disk is full).
    Error(String),
}

/// Trains one run in isolation: a panic becomes a failed run, not a dead sweep.
fn run_one(run: &PlannedRun, out: &Path, existing: store::Existing, worker: usize, display: &Display) -> Outcome {
    let started = |resumed: Option<usize>| display.started(worker, run, resumed);
    let progress = |p: Progress| display.progress(worker, run, p);
    match stored_run::train(&run.spec, out, existing, run.keep_checkpoint, started, progress) {
        Err(e) => Outcome::Error(e.to_string()),
        Ok(Trained::Busy(owner)) => Outcome::Busy(owner),
        Ok(Trained::Stopped { checkpoint, .. }) => Outcome::Stopped { checkpointed: checkpoint.is_some() },
        Ok(Trained::Written { seconds, failure: None, .. }) => Outcome::Completed { seconds },
        Ok(Trained::Written { seconds, failure: Some(reason), .. }) => Outcome::Failed { seconds, reason },
    }
}

/// The expected work of a run, in thousands of multiply-accumulates per
/// episode: each step's updates (the matrix products of
/// [`crate::agents::flops::update_macs`] times the batch; a pixel run's once an
/// agent step, its encoder's [`crate::agents::flops::encoder_macs`] added) plus
/// a fixed cost per environment step; warm-up episodes do no updates. The progress bar counts
/// this, not episodes or runs, so its ETA holds when a sweep moves from cheap
/// runs (DDPG, small networks) to costly ones (SAC, big batches).
#[derive(Debug, Clone, Copy, Default)]
struct RunWork {
    /// Every episode's environment steps.
    per_episode: f64,
    /// A learning episode's updates, on top.
    per_learning_episode: f64,
    /// Episodes without updates.
    random_episodes: usize,
}

impl RunWork {
    fn of(spec: &crate::spec::RunSpec) -> Self {
        const STEP_MACS: f64 = 50_000.0;
        if spec.program.is_some() {
            // Nothing is known of a program's cost: each counts the same.
            return RunWork { per_episode: 1000.0 / spec.episodes as f64, ..RunWork::default() };
        }
        let env = crate::envs::make(spec.env, spec.episode_max_len);
        let act = env.action_dim();
        // A pixel run's algorithm sees the encoder's features, and updates once an agent step.
        let (obs, repeat) = match spec.pixel_settings() {
            Some(p) => (spec.pixels.features, p.action_repeat.max(1)),
            None => (env.observation_dim(), 1),
        };
        let macs = crate::agents::flops::update_macs(spec, obs, act) + crate::agents::flops::encoder_macs(spec);
        // With K actors, one set of updates per K environment steps.
        let update = macs * spec.batch_size as f64 * spec.n_updates_per_step as f64 / spec.actors().max(1) as f64;
        let steps = spec.episode_max_len as f64;
        RunWork {
            per_episode: steps * STEP_MACS / 1000.0,
            per_learning_episode: steps / repeat as f64 * update / 1000.0,
            random_episodes: spec.random_episodes,
        }
    }

    /// The work of the first `episodes` episodes.
    fn through(self, episodes: usize) -> u64 {
        let learning = episodes.saturating_sub(self.random_episodes) as f64;
        (episodes as f64 * self.per_episode + learning * self.per_learning_episode) as u64
    }
}

/// Progress: bars on a terminal, plain log lines otherwise.
///
/// The main bar counts expected work ([`RunWork`]), not runs, so its ETA
/// moves with every episode and does not jump when a long run ends.
struct Display {
    bars: Option<(MultiProgress, ProgressBar, Vec<ProgressBar>)>,
    done: AtomicUsize,
    todo: usize,
    /// For each worker: its current run's work model and the work counted on the main bar.
    counted: Mutex<Vec<(RunWork, u64)>>,
}

impl Display {
    fn new(workers: usize, todo: usize, work: u64, skipped: usize) -> Self {
        let tty = std::io::stderr().is_terminal();
        if skipped > 0 {
            eprintln!("rlsweep: {skipped} run(s) already complete, {todo} to run");
        }
        let bars = tty.then(|| {
            let multi = MultiProgress::with_draw_target(ProgressDrawTarget::stderr());
            let main = multi.add(ProgressBar::new(work));
            main.set_style(
                ProgressStyle::with_template(
                    "{bar:40} {percent}%  {msg} runs  {elapsed_precise} elapsed, ETA {eta_fine}",
                )
                .expect("valid template")
                // Tenths of a second under a minute: a short sweep's ETA is not a jumpy "3s".
                .with_key(
                    "eta_fine",
                    |state: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                        let eta = state.eta();
                        let _ = if eta.as_secs() < 60 {
                            write!(w, "{:.1}s", eta.as_secs_f64())
                        } else {
                            write!(w, "{:#}", indicatif::HumanDuration(eta))
                        };
                    },
                ),
            );
            main.set_message(format!("0/{todo}"));
            let workers = (0..workers)
                .map(|_| {
                    let bar = multi.add(ProgressBar::new_spinner());
                    bar.set_style(ProgressStyle::with_template("  {msg}").expect("valid template"));
                    bar
                })
                .collect();
            (multi, main, workers)
        });
        Display { bars, done: AtomicUsize::new(0), todo, counted: Mutex::new(vec![(RunWork::default(), 0); workers]) }
    }

    /// Moves the main bar by the work `worker`'s run has done since last seen.
    fn count(&self, worker: usize, episode: usize) {
        if let Some((_, main, _)) = &self.bars {
            let mut counted = self.counted.lock().expect("no panic while counting");
            let (model, done) = &mut counted[worker];
            let work = model.through(episode);
            main.inc(work.saturating_sub(*done));
            *done = (*done).max(work);
        }
    }

    fn started(&self, worker: usize, run: &PlannedRun, resumed_at: Option<usize>) {
        let what = match resumed_at {
            Some(episode) => format!("resuming after episode {episode}"),
            None => "starting".to_owned(),
        };
        // The run's work model, once per run rather than per episode.
        self.counted.lock().expect("no panic while counting")[worker] = (RunWork::of(&run.spec), 0);
        self.count(worker, resumed_at.unwrap_or(0));
        match &self.bars {
            Some((_, _, workers)) => {
                workers[worker].set_message(format!("{}  {} seed {}: {what}", short_id(&run.id), run.config, run.seed))
            }
            None => eprintln!("rlsweep: {what} {}  {} seed {}", short_id(&run.id), run.config, run.seed),
        }
    }

    fn progress(&self, worker: usize, run: &PlannedRun, p: Progress) {
        // A program's length is not known ahead: its work counts when it ends.
        if run.spec.program.is_none() {
            self.count(worker, p.episode);
        }
        let of = if p.episodes > 0 { format!("/{}", p.episodes) } else { String::new() };
        if let Some((_, _, workers)) = &self.bars {
            workers[worker].set_message(format!(
                "{}  {} seed {}: episode {}{of}, return {:.1}",
                short_id(&run.id),
                run.config,
                run.seed,
                p.episode,
                p.last_return
            ));
        }
    }

    fn finished(&self, worker: usize, run: &PlannedRun, outcome: &Outcome) {
        let done = self.done.fetch_add(1, Ordering::SeqCst) + 1;
        let what = match outcome {
            Outcome::Completed { seconds } => format!("done in {seconds:.1} s"),
            Outcome::Failed { reason, .. } => format!("FAILED: {reason}"),
            Outcome::Stopped { checkpointed: true } => "stopped, checkpointed".into(),
            Outcome::Stopped { checkpointed: false } => "stopped (no checkpoint written)".into(),
            Outcome::Busy(owner) => format!("skipped: trained by {owner}"),
            Outcome::Error(e) => format!("FAILED to record: {e}"),
        };
        let line = format!("[{done}/{}] {}  {} seed {}: {what}", self.todo, short_id(&run.id), run.config, run.seed);
        match &self.bars {
            Some((multi, main, workers)) => {
                // A run that ended early (failed, stopped) leaves the ETA to the runs still to come.
                self.count(worker, run.spec.episodes);
                main.set_message(format!("{done}/{}", self.todo));
                workers[worker].set_message("idle");
                if !matches!(outcome, Outcome::Completed { .. }) {
                    let _ = multi.println(line);
                }
            }
            None => eprintln!("rlsweep: {line}"),
        }
    }

    fn clear(&self) {
        if let Some((multi, main, workers)) = &self.bars {
            main.finish_and_clear();
            workers.iter().for_each(ProgressBar::finish_and_clear);
            let _ = multi.clear();
        }
    }
}
