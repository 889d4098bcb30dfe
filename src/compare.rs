//! `rlsweep compare DIR... --against DIR`: search methods judged on the same
//! held-out seeds. Each folder is a search (its chosen configuration's
//! held-out runs; for Population-Based Training, the best member's schedule
//! replayed) or a sweep of one configuration (every run). For each: how it
//! was chosen, its tuning budget, the area under the test curve and the final
//! return on the held-out seeds (means with 95% bootstrap intervals), and the
//! paired differences against the `--against` folder on the seeds both hold.

use crate::error::Error;
use crate::report::format::n1;
use crate::search::driver::{self, Budget};
use crate::search::objective::{read_tests, Objective};
use crate::search::pbt;
use crate::search::plan::SearchPlan;
use crate::spec::sweep::{PlannedRun, Sweep};
use crate::stats::robust::{self, Estimate};
use crate::store;
use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// Resamples of every bootstrap here.
const RESAMPLES: usize = 10_000;
/// Seed of the bootstraps (each estimate starts the generator afresh, so a row does not depend on the others).
const BOOTSTRAP_SEED: u64 = 0xc0_3a7e;
/// What `comparison.csv` and `comparison.md` are called in `--out`.
pub const CSV: &str = "comparison.csv";
pub const MARKDOWN: &str = "comparison.md";

/// One folder's held-out result.
#[derive(Debug, Clone)]
pub struct Entry {
    /// The folder as given.
    pub dir: PathBuf,
    /// How the configuration was chosen.
    pub method: String,
    /// The chosen configuration (and a PBT member's schedule).
    pub chosen: String,
    /// What the search's tuning cost (absent for a sweep of one configuration).
    pub budget: Option<Budget>,
    /// Each complete held-out run's (area under the test curve, final return), by seed.
    pub scores: BTreeMap<u64, (f64, f64)>,
    /// Held-out runs planned.
    pub planned: usize,
}

/// A mean over seeds with its 95% interval, and for a difference how many seeds it favours.
#[derive(Debug, Clone, Copy)]
pub struct Pooled {
    pub estimate: Estimate,
    pub seeds: usize,
    /// Seeds with a positive difference (paired only).
    pub wins: usize,
}

/// One row of the table: an entry, its two pooled scores, and its paired differences against the reference.
#[derive(Debug, Clone)]
pub struct Row {
    pub entry: Entry,
    pub area: Pooled,
    pub final_return: Pooled,
    pub paired_area: Pooled,
    pub paired_final: Pooled,
}

fn pooled(x: &[f64]) -> Pooled {
    let estimate = match x.is_empty() {
        true => Estimate { value: f64::NAN, low: f64::NAN, high: f64::NAN },
        false => robust::bootstrap(x, robust::mean, RESAMPLES, &mut crate::rng::seeded(BOOTSTRAP_SEED)),
    };
    Pooled { estimate, seeds: x.len(), wins: x.iter().filter(|&&d| d > 0.0).count() }
}

/// How a search chose: its sampler and its schedule.
fn method(plan: &SearchPlan) -> String {
    if let Some(p) = &plan.pbt {
        return format!(
            "PBT: {} members, {} generations of {} episodes",
            plan.configs.len(),
            plan.schedule.max_episodes / p.interval,
            p.interval
        );
    }
    let sampler = match (plan.tpe, plan.sampler) {
        (Some(t), _) => format!("TPE after {} Sobol points", t.settings.startup),
        (None, crate::search::Sampler::Sobol) => format!("{} configurations of Sobol points", plan.configs.len()),
        (None, _) => format!("{} configurations of random points", plan.configs.len()),
    };
    format!("{sampler}, {}", plan.schedule_text())
}

/// A folder's chosen configurations: how each was chosen, its label, the tuning budget and its held-out runs.
type Chosen = (String, String, Option<Budget>, Vec<PlannedRun>);

/// The held-out runs of a folder and what chose them, per chosen configuration.
fn held_out(dir: &Path, sweep: &Sweep) -> Result<Vec<Chosen>, Error> {
    let bad = |message: String| Error::BadData { path: dir.join(store::PLAN_JSON), message };
    let Some(plan) = &sweep.search else {
        let configs: std::collections::BTreeSet<&str> = sweep.runs.iter().map(|r| r.config_key.as_str()).collect();
        if configs.len() != 1 {
            return Err(bad(format!(
                "a sweep of {} configurations: compare takes a search folder or a sweep of one configuration",
                configs.len()
            )));
        }
        let label = if sweep.runs[0].config.is_empty() { sweep.name.clone() } else { sweep.runs[0].config.clone() };
        return Ok(vec![("one configuration (no search)".into(), label, None, sweep.runs.clone())]);
    };
    let record = driver::read(dir).ok_or_else(|| bad("the search has decided nothing yet (no search.json)".into()))?;
    if record.chosen.is_empty() {
        return Err(bad(format!("the search has not chosen yet ({} rung(s) decided)", record.rungs.len())));
    }
    if plan.pbt.is_some() {
        let best = record.generations.last().and_then(pbt::best).ok_or_else(|| bad("no scored member".into()))?;
        let stages = best.state.schedule.len();
        let label = format!("{} + a schedule of {stages} stage(s)", plan.configs[best.state.root].label);
        return Ok(vec![(method(plan), label, Some(record.budget.clone()), pbt::replay(plan, &best.state))]);
    }
    let of =
        |c: usize| (method(plan), plan.configs[c].label.clone(), Some(record.budget.clone()), plan.final_runs(&[c]));
    Ok(record.chosen.iter().map(|&c| of(c)).collect())
}

/// Reads a folder's held-out runs, one entry per chosen configuration: each
/// complete run's area and final return (the mean of its last `last_tests` test phases).
pub fn entries(dir: &Path, last_tests: usize) -> Result<Vec<Entry>, Error> {
    let sweep = store::read_plan(dir)?;
    let mut entries = Vec::new();
    for (method, chosen, budget, runs) in held_out(dir, &sweep)? {
        let mut scores = BTreeMap::new();
        for run in &runs {
            let Ok(tests) = read_tests(dir, &run.id) else { continue };
            let area = Objective::Area.of(&tests, run.spec.episodes);
            let last = Objective::LastTests(last_tests).of(&tests, run.spec.episodes);
            if let (Some(a), Some(f)) = (area, last) {
                scores.insert(run.seed, (a, f));
            }
        }
        entries.push(Entry { dir: dir.to_owned(), method, chosen, budget, scores, planned: runs.len() });
    }
    Ok(entries)
}

/// Compares every entry with `reference` (itself among them or not) on the seeds both hold.
pub fn rows(entries: Vec<Entry>, reference: &Entry) -> Vec<Row> {
    entries
        .into_iter()
        .map(|entry| {
            let of = |pick: fn(&(f64, f64)) -> f64| -> (Pooled, Pooled) {
                let own: Vec<f64> = entry.scores.values().map(pick).collect();
                let paired: Vec<f64> = (entry.scores.iter())
                    .filter_map(|(seed, s)| reference.scores.get(seed).map(|r| pick(s) - pick(r)))
                    .collect();
                (pooled(&own), pooled(&paired))
            };
            let (area, paired_area) = of(|s| s.0);
            let (final_return, paired_final) = of(|s| s.1);
            Row { entry, area, final_return, paired_area, paired_final }
        })
        .collect()
}

fn interval(p: &Pooled) -> String {
    format!("{} [{}, {}]", n1(p.estimate.value), n1(p.estimate.low), n1(p.estimate.high))
}

fn within(x: &Pooled, of: &Pooled) -> &'static str {
    match x.estimate.value >= of.estimate.low && x.estimate.value <= of.estimate.high {
        true => "yes",
        false => "no",
    }
}

fn name(dir: &Path) -> String {
    dir.file_name().map_or_else(|| dir.display().to_string(), |n| n.to_string_lossy().into_owned())
}

/// The table as Markdown: one row per folder, the reference's interval the test of "within".
pub fn markdown(rows: &[Row], reference: &Row, last_tests: usize) -> String {
    let mut t = format!(
        "Held-out seeds: the area under the test curve (mean test return over every test phase) and the final \
         return (mean of the last {last_tests} test phases), means over the seeds with 95% bootstrap intervals \
         ({RESAMPLES} resamples); paired: the folder minus `{}` on the seeds both hold, with the seeds it is ahead on. \
         \"Within\": the mean inside `{}`'s interval.\n\n",
        name(&reference.entry.dir),
        name(&reference.entry.dir)
    );
    t.push_str(
        "| folder | method | chosen | tuning episodes | env steps | training s | seeds | area | final return | paired area | paired final | within (area / final) |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let (episodes, steps, cpu) = match &r.entry.budget {
            Some(b) => {
                (b.tuning_episodes.to_string(), b.tuning_env_steps.to_string(), format!("{:.0}", b.tuning_cpu_s))
            }
            None => ("—".into(), "—".into(), "—".into()),
        };
        let paired = |p: &Pooled| format!("{} ({} of {})", interval(p), p.wins, p.seeds);
        let _ = writeln!(
            t,
            "| {} | {} | {} | {episodes} | {steps} | {cpu} | {} of {} | {} | {} | {} | {} | {} / {} |",
            name(&r.entry.dir),
            r.entry.method,
            r.entry.chosen.replace('|', "\\|"),
            r.area.seeds,
            r.entry.planned,
            interval(&r.area),
            interval(&r.final_return),
            paired(&r.paired_area),
            paired(&r.paired_final),
            within(&r.area, &reference.area),
            within(&r.final_return, &reference.final_return)
        );
    }
    t
}

/// The table as CSV, one row per folder.
pub fn csv(rows: &[Row]) -> String {
    let mut t = String::from(
        "folder,method,chosen,tuning_episodes,tuning_env_steps,tuning_cpu_s,seeds,planned,\
         area,area_low,area_high,final,final_low,final_high,\
         paired_area,paired_area_low,paired_area_high,area_wins,paired_seeds,\
         paired_final,paired_final_low,paired_final_high,final_wins\n",
    );
    let quoted = |s: &str| format!("\"{}\"", s.replace('"', "\"\""));
    let e = |p: &Pooled| format!("{},{},{}", p.estimate.value, p.estimate.low, p.estimate.high);
    for r in rows {
        let budget = match &r.entry.budget {
            Some(b) => format!("{},{},{:.1}", b.tuning_episodes, b.tuning_env_steps, b.tuning_cpu_s),
            None => ",,".into(),
        };
        let _ = writeln!(
            t,
            "{},{},{},{budget},{},{},{},{},{},{},{},{},{}",
            quoted(&name(&r.entry.dir)),
            quoted(&r.entry.method),
            quoted(&r.entry.chosen),
            r.area.seeds,
            r.entry.planned,
            e(&r.area),
            e(&r.final_return),
            e(&r.paired_area),
            r.paired_area.wins,
            r.paired_area.seeds,
            e(&r.paired_final),
            r.paired_final.wins
        );
    }
    t
}

/// Reads every folder and `against`, and gives the Markdown table; with `out`, writes it and the CSV there.
pub fn compare(dirs: &[PathBuf], against: &Path, out: Option<&Path>) -> Result<String, Error> {
    let last_tests = store::read_plan(against)?.report.last_tests;
    let mut reference = entries(against, last_tests)?;
    if reference.len() != 1 {
        return Err(Error::BadData {
            path: against.join(store::PLAN_JSON),
            message: format!(
                "the search chose {} configurations; the folder paired against holds one",
                reference.len()
            ),
        });
    }
    let reference = reference.remove(0);
    let mut all = Vec::new();
    for dir in dirs {
        all.extend(entries(dir, last_tests)?);
    }
    let reference_row = rows(vec![reference.clone()], &reference).remove(0);
    let rows = rows(all, &reference);
    let table = markdown(&rows, &reference_row, last_tests);
    if let Some(out) = out {
        std::fs::create_dir_all(out).map_err(|source| Error::Io { path: out.to_owned(), source })?;
        for (file, text) in [(CSV, csv(&rows)), (MARKDOWN, table.clone())] {
            let path = out.join(file);
            std::fs::write(&path, text).map_err(|source| Error::Io { path, source })?;
        }
    }
    Ok(table)
}
