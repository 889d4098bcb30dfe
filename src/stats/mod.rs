//! Statistics of a sweep folder: across-seed aggregates per configuration and
//! episode, final returns, robust comparisons, durations; and the
//! `summary/` CSVs that hold them.

pub mod aggregate;
pub mod efficiency;
mod finals;
mod ranking;
mod reduced;
pub mod references;
mod resample;
pub mod robust;
mod runs_read;
pub mod step_grid;
mod summary_csvs;

pub use finals::{AllRuns, Comparison, ConfigStats};
pub use ranking::{best_config, best_in_order, compared_pairs, drawn_configs, MAX_DRAWN, MAX_PAIRWISE};
pub use reduced::{Batch, XMeans};
pub use runs_read::READ_FILES;
pub use summary_csvs::summary_csvs;

use crate::error::Error;
use crate::integrity;
use crate::rng;
use crate::spec::sweep::{PlannedRun, Sweep};
use crate::store::{self, RunInfo, RunState};
use aggregate::{Aggregate, Source};
use reduced::Reduced;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Bootstrap resamples for every interval of the report.
pub const BOOTSTRAP_REPS: usize = 2000;
/// Seed of the bootstrap generator: fixed, so a report is reproducible.
pub const BOOTSTRAP_SEED: u64 = 0;
/// Seed of the bootstrap of the all-runs statistics (only drawn where a
/// configuration has failed runs, so the completed-runs numbers never move).
pub const BOOTSTRAP_SEED_ALL_RUNS: u64 = 1;
/// Seed of the bootstraps of the IQM curves and the final-return aggregates (their own, so the numbers above never move).
pub const BOOTSTRAP_SEED_EFFICIENCY: u64 = 2;

/// How a failed run enters the statistics, as the report and the check say it.
pub const FAILED_RUN_SCORE: &str = "a failed (diverged) run scores the lowest test-phase mean that any run of the \
     sweep recorded on its environment: it counts as the worst outcome seen, not as a run that never existed";

/// The three per-episode metrics of the study's figures.
pub const METRICS: [Metric; 3] = [Metric::Return, Metric::RunningMean, Metric::Test];

/// A per-episode quantity plotted across seeds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Metric {
    /// Return of each training episode (episodes.csv `return`).
    Return,
    /// Running mean of the last 100 episodes (episodes.csv `running_mean_100`).
    RunningMean,
    /// Test-phase mean return (tests.csv `mean`).
    Test,
}

impl Metric {
    /// Short name, used in file names and CSVs.
    pub fn name(self) -> &'static str {
        match self {
            Metric::Return => "return",
            Metric::RunningMean => "running_mean_100",
            Metric::Test => "test_return",
        }
    }

    /// Axis label.
    pub fn label(self) -> &'static str {
        match self {
            Metric::Return => "return per episode",
            Metric::RunningMean => "running mean of the last 100 episodes",
            Metric::Test => "test-phase mean return",
        }
    }
}

/// A stored run of the folder.
#[derive(Debug, Clone)]
pub struct StoredRun {
    /// What the plan says of it.
    pub planned: PlannedRun,
    /// What its run folder holds ([`store::stored`]: done, failed, corrupt or todo).
    pub state: RunState,
    /// Its final return (completed runs only).
    pub final_return: Option<f64>,
    /// What it counts as in the all-runs statistics: its final return when
    /// completed, [`FAILED_RUN_SCORE`] when failed; `None` when not finished.
    pub score: Option<f64>,
}

impl StoredRun {
    /// Its run.json, if it has finished (completed or failed) and its files are intact.
    pub fn info(&self) -> Option<&RunInfo> {
        self.state.info()
    }

    /// Completed, its files intact.
    pub fn is_done(&self) -> bool {
        matches!(self.state, RunState::Done(_))
    }

    /// Failed, its files intact.
    pub fn is_failed(&self) -> bool {
        matches!(self.state, RunState::Failed(_))
    }

    /// Why its run folder cannot be trusted, when it is corrupt.
    pub fn corrupt(&self) -> Option<&str> {
        match &self.state {
            RunState::Corrupt(reason) => Some(reason),
            _ => None,
        }
    }
}

/// Durations of one group of runs (environment × replay × algorithm).
#[derive(Debug, Clone)]
pub struct Durations {
    /// Environment id.
    pub env: String,
    /// Replay kind.
    pub replay: String,
    /// Algorithm id.
    pub algorithm: String,
    /// Runs timed.
    pub runs: usize,
    /// Mean duration of one run, in seconds.
    pub mean_s: f64,
    /// Shortest run, in seconds.
    pub min_s: f64,
    /// Longest run, in seconds.
    pub max_s: f64,
    /// Sum of the runs' durations, in seconds.
    pub total_s: f64,
}

/// Everything the report shows.
#[derive(Debug, Clone)]
pub struct Summary {
    /// The sweep, from plan.json.
    pub sweep: Sweep,
    /// What the x of the per-episode aggregates counts (episodes, or steps on a grid).
    pub x_axis: step_grid::XAxis,
    /// Every planned run with what is stored of it.
    pub runs: Vec<StoredRun>,
    /// Configurations in plan order.
    pub configs: Vec<ConfigStats>,
    /// Per-episode aggregates of each metric, by configuration key then episode.
    pub per_episode: BTreeMap<Metric, Vec<Aggregate>>,
    /// The compared pairs of configurations ([`compared_pairs`]).
    pub comparisons: Vec<Comparison>,
    /// Durations per environment × replay × algorithm.
    pub durations: Vec<Durations>,
    /// Mean steps and seconds per episode of each configuration's complete runs, by configuration key.
    pub x_means: BTreeMap<String, XMeans>,
    /// Complete runs without test phases (programs logging none).
    pub untested_runs: usize,
    /// IQM of the test return at each test phase, per configuration.
    pub iqm_curves: Vec<efficiency::IqmPoint>,
    /// Median / IQM / mean / optimality gap of final returns, per group.
    pub final_aggregates: Vec<efficiency::FinalAggregate>,
    /// Each reference curve beside the configurations it belongs to.
    pub references: Vec<references::ReferenceComparison>,
    /// Sweep wall time: first run start to last run end, in seconds (across resumes).
    pub wall_s: f64,
    /// Sum of all run durations, in seconds.
    pub total_s: f64,
    /// SHA-256 of the files this summary read ([`READ_FILES`] of each
    /// complete run), by path: the manifest takes them rather than read them again.
    pub run_file_hashes: BTreeMap<PathBuf, String>,
}

/// Most runs whose curves [`summarize`] holds at once (more when one configuration has more).
pub const BATCH_RUNS: usize = 1024;

/// Reads a sweep folder and computes every statistic of the report.
pub fn summarize(dir: &Path) -> Result<Summary, Error> {
    summarize_with(dir, BATCH_RUNS, &mut |_| Ok(()))
}

/// [`summarize`], reading whole configurations of at most `batch_runs` runs
/// at a time and handing each batch's complete runs with their curves to
/// `each` (the report writes the runs' own curves from them); only a batch's
/// curves are held at once, and the statistics do not depend on `batch_runs`.
pub fn summarize_with(
    dir: &Path,
    batch_runs: usize,
    each: &mut dyn FnMut(&Batch<'_>) -> Result<(), Error>,
) -> Result<Summary, Error> {
    let mut sweep = store::read_plan(dir)?;
    // A search's report is of its held-out runs (of its highest rung until they are planned); its
    // rungs are the search section's.
    if sweep.search.is_some() {
        use crate::search::plan::Role;
        let highest = sweep.runs.iter().filter_map(|r| r.role).max_by_key(|role| match role {
            Role::Rung { rung } => *rung,
            Role::Final => usize::MAX,
        });
        sweep.runs.retain(|r| r.role == highest);
    }
    let by_steps = sweep
        .runs
        .iter()
        .any(|r| r.spec.program.as_ref().is_some_and(|p| p.metrics.x == crate::program::XUnit::GlobalStep));
    let last_tests = sweep.report.last_tests;
    // The step grid's spacing, when not given, depends on the longest run: such
    // sweeps (programs logging a global step) hold their curves until all are read.
    let fixed = match (by_steps, sweep.report.step_grid) {
        (false, _) => Some(step_grid::XAxis::Episode),
        (true, Some(given)) => Some(step_grid::XAxis::Steps { spacing: step_grid::spacing(Some(given), 0) }),
        (true, None) => None,
    };
    // The IQM curves' bootstrap is one seeded chain over the configurations
    // in plan order, so it runs beside the reading, fed each configuration's
    // test curves as its batch is read (the order the configurations first
    // appear in the plan, which is the batches' order).
    let (read, reduced, x_axis, (iqm_curves, mut boot)) = std::thread::scope(|scope| {
        let (tx, rx) = std::sync::mpsc::channel::<(String, Vec<Vec<(i64, f64)>>)>();
        let iqm = scope.spawn(move || {
            let mut boot = rng::seeded(BOOTSTRAP_SEED_EFFICIENCY);
            let mut points = Vec::new();
            for (key, tests) in rx {
                let tests: Vec<&[(i64, f64)]> = tests.iter().map(Vec::as_slice).collect();
                for (episode, n, iqm) in efficiency::iqm_curve(&tests, &mut boot) {
                    points.push(efficiency::IqmPoint { config_key: key.clone(), episode, n, iqm });
                }
            }
            (points, boot)
        });
        let mut reduced = Reduced::default();
        let mut held: Vec<(&PlannedRun, efficiency::RunCurves)> = Vec::new();
        let read = runs_read::read_runs(dir, &sweep, batch_runs, &mut |batch| {
            each(batch)?;
            for runs in reduced::configs_of(batch) {
                let tests = runs.iter().map(|(_, c)| c.tests.clone()).collect();
                // The receiver stops only once every sender is gone.
                tx.send((runs[0].0.config_key.clone(), tests)).expect("the IQM chain receives");
            }
            match fixed {
                Some(x_axis) => reduced.add(batch, x_axis, last_tests),
                None => held.extend(batch.iter().cloned()),
            }
            Ok(())
        });
        drop(tx);
        let x_axis = fixed.unwrap_or_else(|| {
            let longest = held.iter().filter_map(|(_, c)| c.env_steps.last().copied()).max().unwrap_or(0);
            step_grid::XAxis::Steps { spacing: step_grid::spacing(sweep.report.step_grid, longest) }
        });
        if !held.is_empty() {
            reduced.add(&held, x_axis, last_tests);
        }
        drop(held);
        let iqm = iqm.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        (read, reduced, x_axis, iqm)
    });
    let runs_read::ReadRuns { mut runs, hashes } = read?;
    let Reduced { per_episode, finals, x_means, untested, .. } = reduced.finish();
    for run in &mut runs {
        run.final_return = finals.get(&run.planned.id).copied();
        run.score = run.final_return;
    }
    score_failed_runs(dir, &mut runs)?;

    // Configurations in plan order.
    let mut order: Vec<(String, String)> = Vec::new();
    for r in &sweep.runs {
        if !order.iter().any(|(k, _)| *k == r.config_key) {
            order.push((r.config_key.clone(), r.config.clone()));
        }
    }
    // Each configuration's runs in plan order, found once.
    let mut of_configs: BTreeMap<&str, Vec<&StoredRun>> = BTreeMap::new();
    for r in &runs {
        of_configs.entry(r.planned.config_key.as_str()).or_default().push(r);
    }
    // Independent chains (each bootstrap draws from its own seeded generator
    // in a fixed order), so side by side.
    let ((configs, comparisons), final_aggregates) = rayon::join(
        || finals::config_stats(&order, &of_configs),
        || efficiency::final_aggregates(&runs, &sweep.report, &mut boot),
    );
    drop(of_configs);
    let references = references::compare(&sweep.report.references, &configs, &per_episode);
    let (durations, wall_s, total_s) = durations(&runs);
    Ok(Summary {
        sweep,
        x_axis,
        runs,
        configs,
        per_episode,
        comparisons,
        durations,
        x_means,
        untested_runs: untested,
        iqm_curves,
        final_aggregates,
        references,
        wall_s,
        total_s,
        run_file_hashes: hashes,
    })
}

impl Summary {
    /// What a run's final return is, in words: "mean of its last K test
    /// phases", or for runs without test phases (programs logging none) of
    /// their last K training returns.
    pub fn final_return_rule(&self) -> String {
        let k = self.sweep.report.last_tests;
        let (untested, complete) = (self.untested_runs, self.runs.iter().filter(|r| r.is_done()).count());
        let returns = match self.x_axis {
            step_grid::XAxis::Episode => format!("last {k} training returns"),
            step_grid::XAxis::Steps { spacing } => {
                format!("training return at the last {k} points of the {spacing}-step grid")
            }
        };
        match untested {
            0 => format!("mean of its last {k} test phases"),
            n if n == complete => format!("mean of its {returns} (the runs log no test phases)"),
            _ => format!("mean of its last {k} test phases (a run without test phases: of its {returns})"),
        }
    }
}

/// Gives every failed run its score ([`FAILED_RUN_SCORE`]): the lowest finite
/// test-phase mean of any intact run (completed or failed) of its environment.
/// A failed run of an environment on which no run has a finite test phase
/// keeps no score (it stays out of the statistics, as it did before).
fn score_failed_runs(dir: &Path, runs: &mut [StoredRun]) -> Result<(), Error> {
    let failed = |r: &StoredRun| r.is_failed();
    if !runs.iter().any(failed) {
        return Ok(());
    }
    let finished: Vec<(usize, PathBuf)> = runs
        .iter()
        .enumerate()
        .filter(|(_, r)| r.info().is_some())
        .map(|(i, r)| (i, store::run_dir(dir, &r.planned.id).join(store::TESTS_CSV)))
        .collect();
    for (i, tests) in &finished {
        if failed(&runs[*i]) {
            integrity::check_csv(tests, &["episode", "mean", "std", "min", "max", "mean_steps"], "episode")?;
        }
    }
    let sources: Vec<Source<'_>> = finished
        .iter()
        .map(|(i, path)| Source { config_key: &runs[*i].planned.config_key, run_id: &runs[*i].planned.id, path })
        .collect();
    let lowest: BTreeMap<String, f64> = aggregate::lowest_test_means(&sources)?.into_iter().collect();
    let mut worst: BTreeMap<String, f64> = BTreeMap::new();
    for r in runs.iter() {
        if let Some(&low) = lowest.get(&r.planned.id) {
            let w = worst.entry(r.planned.spec.env_name()).or_insert(low);
            *w = w.min(low);
        }
    }
    for r in runs.iter_mut().filter(|r| failed(r)) {
        r.score = worst.get(&r.planned.spec.env_name()).copied();
    }
    Ok(())
}

/// The corrupt runs of a summary, as `id: reason`.
pub fn corrupt_runs(s: &Summary) -> Vec<String> {
    s.runs.iter().filter_map(|r| r.corrupt().map(|reason| format!("{}: {reason}", r.planned.id))).collect()
}

fn durations(runs: &[StoredRun]) -> (Vec<Durations>, f64, f64) {
    let mut groups: BTreeMap<(String, String, String), Vec<f64>> = BTreeMap::new();
    let (mut first, mut last) = (None::<std::time::SystemTime>, None::<std::time::SystemTime>);
    for r in runs {
        let RunState::Done(info) = &r.state else {
            continue;
        };
        let s = &r.planned.spec;
        let (replay, algorithm) = s.method();
        groups.entry((s.env_name(), replay, algorithm)).or_default().push(info.duration_s);
        if let (Ok(a), Ok(b)) = (humantime::parse_rfc3339(&info.started), humantime::parse_rfc3339(&info.finished)) {
            first = Some(first.map_or(a, |f| f.min(a)));
            last = Some(last.map_or(b, |l| l.max(b)));
        }
    }
    let wall = match (first, last) {
        (Some(a), Some(b)) => b.duration_since(a).unwrap_or_default().as_secs_f64(),
        _ => 0.0,
    };
    let mut total = 0.0;
    let rows = groups
        .into_iter()
        .map(|((env, replay, algorithm), d)| {
            let sum: f64 = d.iter().sum();
            total += sum;
            Durations {
                env,
                replay,
                algorithm,
                runs: d.len(),
                mean_s: sum / d.len() as f64,
                min_s: d.iter().copied().fold(f64::INFINITY, f64::min),
                max_s: d.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                total_s: sum,
            }
        })
        .collect();
    (rows, wall, total)
}
