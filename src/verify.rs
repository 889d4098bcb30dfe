//! `rlsweep verify DIR`: re-runs a seeded sample of a sweep folder's complete
//! runs into a temporary folder and compares their CSVs' SHA-256 with the
//! stored run.json — the user's proof that a report reproduces on their machine.
//! With `--episodes N` each chosen run is re-run for its first N episodes only
//! and compared with the first rows of its CSVs: a run's first N episodes do
//! not depend on its length, so this checks the same trajectory at a fraction
//! of the cost (program runs are always re-run whole).
//! Runs of this binary's numerics version give the same bytes on any CPU; a
//! run of another numerics version cannot be compared byte for byte.

use crate::provenance::{self, Cpu};
use crate::spec::sweep::PlannedRun;
use crate::spec::{short_id, RunSpec};
use crate::store::{self, EpisodeEnd, RunInfo, RunState, Times};
use crate::{rng, train, Error};
use rayon::prelude::*;
use std::path::Path;
use std::time::SystemTime;

/// How many runs to re-run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sample {
    /// This many, chosen with the seeded generator (all of them if fewer are complete).
    Count(usize),
    /// Every complete run.
    All,
}

impl std::str::FromStr for Sample {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "all" => Ok(Sample::All),
            _ => match s.parse::<usize>() {
                Ok(k) if k >= 1 => Ok(Sample::Count(k)),
                _ => Err(format!("`{s}` is neither a count of runs (1 or more) nor `all`")),
            },
        }
    }
}

/// What re-running one run showed.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Both CSVs hash as stored.
    Reproduced,
    /// A CSV differs: which, and its first differing line (1-based) on each side.
    Differs { file: &'static str, line: usize, stored: String, rerun: String },
    /// A CSV differs, and the run was trained with another numerics version
    /// than this binary computes ([`provenance::NUMERICS_VERSION`]; 0: the
    /// BLAS of the CPU it names): the bytes cannot be compared, so this is not
    /// a failure to reproduce.
    OtherNumerics { file: &'static str, line: usize, trained: u32, trained_on: Cpu },
}

/// The result of a verification.
#[derive(Debug, Clone)]
pub struct Verification {
    /// Each re-run run, in plan order.
    pub runs: Vec<(PlannedRun, Outcome)>,
    /// Runs left out because their files do not match their run.json (`id: reason`).
    pub corrupt: Vec<String>,
}

/// Picks the runs to re-run: `sample` of the complete, intact runs, drawn
/// with a generator seeded by `seed`, returned in plan order.
pub fn choose(complete: &[PlannedRun], sample: Sample, seed: u64) -> Vec<PlannedRun> {
    let k = match sample {
        Sample::All => complete.len(),
        Sample::Count(k) => k.min(complete.len()),
    };
    let mut picked = rand::seq::index::sample(&mut rng::seeded(seed), complete.len(), k).into_vec();
    picked.sort_unstable();
    picked.into_iter().map(|i| complete[i].clone()).collect()
}

/// Re-runs the chosen runs of `dir` (in parallel, on rayon's pool) and
/// compares them: whole, or their first `episodes` episodes.
pub fn verify(dir: &Path, sample: Sample, seed: u64, episodes: Option<usize>) -> Result<Verification, Error> {
    let sweep = store::read_plan(dir)?;
    let mut complete = Vec::new();
    let mut infos = std::collections::HashMap::new();
    let mut corrupt = Vec::new();
    for run in &sweep.runs {
        match store::stored(dir, &run.id) {
            RunState::Done(info) => {
                complete.push(run.clone());
                infos.insert(run.id.clone(), info);
            }
            RunState::Corrupt(reason) => corrupt.push(format!("{}: {reason}", run.id)),
            _ => {}
        }
    }
    let chosen = choose(&complete, sample, seed);
    let tmp = tempfile::Builder::new()
        .prefix("rlsweep-verify-")
        .tempdir()
        .map_err(|source| Error::Io { path: std::env::temp_dir(), source })?;
    eprintln!("rlsweep: re-running {} of {} complete runs into {}", chosen.len(), complete.len(), tmp.path().display());
    let outcomes: Vec<Result<Outcome, Error>> =
        chosen.par_iter().map(|run| rerun(dir, tmp.path(), run, &infos[&run.id], episodes)).collect();
    let mut runs = Vec::new();
    for (run, outcome) in chosen.into_iter().zip(outcomes) {
        runs.push((run, outcome?));
    }
    Ok(Verification { runs, corrupt })
}

/// The spec of the first `episodes` (at least one round of actors) of
/// `spec`'s run; `spec` itself for a program run or when it is no longer.
pub fn prefix(spec: &RunSpec, episodes: usize) -> RunSpec {
    let k = spec.actors().max(1);
    let n = (episodes - episodes % k).max(k);
    if spec.program.is_some() || n >= spec.episodes {
        return spec.clone();
    }
    RunSpec { episodes: n, ..spec.clone() }
}

fn rerun(
    dir: &Path,
    tmp: &Path,
    run: &PlannedRun,
    stored_info: &RunInfo,
    episodes: Option<usize>,
) -> Result<Outcome, Error> {
    let spec = episodes.map_or_else(|| run.spec.clone(), |n| prefix(&run.spec, n));
    let started = SystemTime::now();
    let mut episode_ends = Vec::new();
    let result = train::train(&spec, |p| episode_ends.push(EpisodeEnd::now(&p)))?;
    let times = Times::of_one_process(started, episode_ends);
    let new_dir = store::write_run(tmp, &spec, &result, times, store::Existing::Replace)?;
    let stored_dir = store::run_dir(dir, &run.id);
    for file in [store::EPISODES_CSV, store::TESTS_CSV] {
        let read = |d: &Path| {
            let path = d.join(file);
            std::fs::read_to_string(&path).map_err(|source| Error::ReadInput { path, source })
        };
        let (mut stored, rerun) = (read(&stored_dir)?, read(&new_dir)?);
        if spec.episodes < run.spec.episodes {
            // The stored rows of the re-run's episodes (and test phases) only.
            stored = stored.split_inclusive('\n').take(rerun.lines().count()).collect();
        }
        if stored != rerun {
            let (line, stored, rerun) = first_difference(&stored, &rerun);
            eprintln!("rlsweep: re-ran {}: {file} differs", short_id(&run.id));
            let trained = stored_info.versions.numerics;
            if trained != provenance::NUMERICS_VERSION {
                return Ok(Outcome::OtherNumerics { file, line, trained, trained_on: stored_info.cpu.clone() });
            }
            return Ok(Outcome::Differs { file, line, stored, rerun });
        }
    }
    let part = if spec.episodes < run.spec.episodes {
        format!(" (its first {} of {} episodes)", spec.episodes, run.spec.episodes)
    } else {
        String::new()
    };
    eprintln!("rlsweep: re-ran {}{part}: same bytes", short_id(&run.id));
    Ok(Outcome::Reproduced)
}

/// The first line (1-based) where two texts differ, and that line on each side
/// (`<end of file>` past the end of one).
pub fn first_difference(a: &str, b: &str) -> (usize, String, String) {
    let (mut la, mut lb) = (a.lines(), b.lines());
    let mut n = 0;
    loop {
        n += 1;
        match (la.next(), lb.next()) {
            (Some(x), Some(y)) if x == y => continue,
            (None, None) => return (n, "<end of file>".into(), "<end of file>".into()),
            (x, y) => {
                let show = |l: Option<&str>| l.map_or("<end of file>".to_owned(), str::to_owned);
                return (n, show(x), show(y));
            }
        }
    }
}

/// One line per run: `reproduced` or `differs` with the first differing line.
pub fn describe(run: &PlannedRun, outcome: &Outcome) -> String {
    let who = format!("{}  {} seed {}", short_id(&run.id), run.config, run.seed);
    match outcome {
        Outcome::Reproduced => format!("reproduced  {who}"),
        Outcome::Differs { file, line, stored, rerun } => {
            format!("differs     {who}: {file} line {line}: stored `{stored}`, re-run `{rerun}`")
        }
        Outcome::OtherNumerics { file, line, trained, trained_on } => {
            let how = if *trained == 0 {
                format!("numerics 0 (the BLAS of its CPU, {})", trained_on.describe())
            } else {
                format!("numerics {trained}")
            };
            format!(
                "not comparable  {who}: {file} differs from line {line}, but it was trained with {how} and this \
                 rlsweep computes numerics {}: bytes compare only within one numerics version",
                provenance::NUMERICS_VERSION
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_difference_finds_the_line() {
        assert_eq!(first_difference("a\nb\nc\n", "a\nx\nc\n"), (2, "b".into(), "x".into()));
        assert_eq!(first_difference("a\nb\n", "a\n"), (2, "b".into(), "<end of file>".into()));
    }

    #[test]
    fn the_sample_is_seeded_and_in_plan_order() {
        let sweep = crate::spec::sweep::parse_sweep("name: t\nseeds: 10\nparams: {episodes: 1}\n", Path::new("t.yaml"))
            .unwrap();
        let a = choose(&sweep.runs, Sample::Count(3), 7);
        assert_eq!(a.len(), 3);
        assert_eq!(a, choose(&sweep.runs, Sample::Count(3), 7));
        assert!(a.windows(2).all(|w| w[0].seed < w[1].seed));
        assert_ne!(
            (0..5).map(|s| choose(&sweep.runs, Sample::Count(3), s)).collect::<Vec<_>>()[..],
            vec![a.clone(); 5][..],
            "different seeds should pick differently"
        );
        assert_eq!(choose(&sweep.runs, Sample::All, 0).len(), 10);
        assert_eq!(choose(&sweep.runs, Sample::Count(50), 0).len(), 10);
        assert!("0".parse::<Sample>().is_err() && "all".parse::<Sample>() == Ok(Sample::All));
    }

    #[test]
    fn a_prefix_is_whole_rounds_and_never_longer_than_the_run() {
        let spec = RunSpec { episodes: 300, ..RunSpec::default() };
        assert_eq!(prefix(&spec, 30).episodes, 30);
        assert_eq!(prefix(&spec, 500).episodes, 300);
        let d4pg = RunSpec {
            algorithm: crate::spec::Algorithm::D4pg,
            d4pg: crate::spec::D4pgSpec { actors: 4, ..Default::default() },
            test: crate::spec::TestSpec { every_n_episode: 4, n_tests: 10 },
            ..spec
        };
        assert!(d4pg.problems().is_empty());
        assert_eq!(prefix(&d4pg, 30).episodes, 28, "whole rounds of 4 actors");
        assert_eq!(prefix(&d4pg, 2).episodes, 4, "at least one round");
        assert!(prefix(&d4pg, 30).problems().is_empty());
    }
}
