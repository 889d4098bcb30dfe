//! A program's metrics, normalised into the records of a built-in run.
//!
//! With `x: episode`, each `episode_return` point is the episode its x
//! numbers. With `x: global_step`, each point is one finished episode (as
//! CleanRL logs `charts/episodic_return` at the step it ended), numbered in
//! step order; its `steps` is the difference of consecutive x (the first:
//! its x), so the cumulative steps of episodes.csv are the program's x. A
//! test phase belongs to the training episode of the same x (with steps: the
//! last one that ended at or before it). `running_mean_100` is computed as
//! the built-in trainer computes it. Unmapped test statistics are NaN,
//! unmapped episode lengths (with `x: episode`) 0.

use super::{MetricsSpec, XUnit};
use crate::train::{EpisodeRecord, RunResult, TestRecord};
use std::collections::{BTreeMap, VecDeque};

/// `(x, value)` points per rlsweep metric, and what the readers noticed.
#[derive(Debug, Clone, Default)]
pub struct Points {
    /// Points of each metric, in the order read.
    pub series: BTreeMap<String, Vec<(f64, f64)>>,
    /// Records left out and why (CRC mismatches, a cut last record).
    pub notes: Vec<String>,
    /// Every scalar tag a TensorBoard file held (to name them when a mapped one is missing).
    pub tags: std::collections::BTreeSet<String>,
}

impl Points {
    /// Adds a point of `metric`.
    pub fn push(&mut self, metric: &str, x: f64, value: f64) {
        self.series.entry(metric.to_owned()).or_default().push((x, value));
    }

    /// The points of `metric` (none if it has none).
    pub fn get(&self, metric: &str) -> &[(f64, f64)] {
        self.series.get(metric).map_or(&[], Vec::as_slice)
    }
}

/// The run's records from its points, or why they do not form a run.
pub fn records(points: &Points, metrics: &MetricsSpec) -> Result<RunResult, String> {
    let returns = sorted(points.get("episode_return"), "episode_return")?;
    if returns.is_empty() {
        return Err(format!(
            "the program wrote no `{}` values (episode_return)",
            metrics.column("episode_return").unwrap_or("?")
        ));
    }
    let at = |metric: &str| -> Result<BTreeMap<i64, f64>, String> {
        Ok(sorted(points.get(metric), metric)?.into_iter().map(|(x, v)| (x as i64, v)).collect())
    };
    let lengths = at("episode_steps")?;
    let mut episodes = Vec::with_capacity(returns.len());
    let mut last_100: VecDeque<f64> = VecDeque::new();
    let mut episode_at_x = Vec::with_capacity(returns.len());
    let mut previous_x = 0i64;
    for (i, &(x, ret)) in returns.iter().enumerate() {
        let x = x as i64;
        let (episode, steps) = match metrics.x {
            XUnit::Episode if x < 1 => return Err(format!("episode numbers start at 1, but x is {x}")),
            XUnit::Episode => (x as usize, lengths.get(&x).map_or(0, |&s| s as usize)),
            XUnit::GlobalStep => (i + 1, lengths.get(&x).map_or((x - previous_x).max(0) as usize, |&s| s as usize)),
        };
        previous_x = x;
        if last_100.len() == 100 {
            last_100.pop_front();
        }
        last_100.push_back(ret);
        episodes.push(EpisodeRecord {
            episode,
            steps,
            ret,
            running_mean_100: last_100.iter().sum::<f64>() / last_100.len() as f64,
            metrics: Vec::new(),
        });
        episode_at_x.push((x, episode));
    }
    let (std, min, max, mean_steps) = (at("test_std")?, at("test_min")?, at("test_max")?, at("test_steps")?);
    let mut tests = Vec::new();
    for (x, mean) in sorted(points.get("test_return"), "test_return")? {
        let x = x as i64;
        let episode = match metrics.x {
            XUnit::Episode => x.max(0) as usize,
            XUnit::GlobalStep => episode_at_x.iter().take_while(|(ex, _)| *ex <= x).last().map_or(0, |&(_, e)| e),
        };
        let stat = |m: &BTreeMap<i64, f64>| m.get(&x).copied().unwrap_or(f64::NAN);
        tests.push(TestRecord {
            episode,
            mean,
            std: stat(&std),
            min: stat(&min),
            max: stat(&max),
            mean_steps: stat(&mean_steps),
        });
    }
    let failure = returns.iter().any(|(_, r)| !r.is_finite()).then(|| "the program logged a non-finite return".into());
    Ok(RunResult { episodes, tests, failure, ..RunResult::default() })
}

/// Points in increasing x; a repeated x keeps its last value (a program
/// restarted from its own checkpoint rewrites what it had logged).
fn sorted(points: &[(f64, f64)], metric: &str) -> Result<Vec<(f64, f64)>, String> {
    let mut by_x: BTreeMap<i64, f64> = BTreeMap::new();
    for &(x, v) in points {
        if !x.is_finite() || x.fract() != 0.0 {
            return Err(format!("x of `{metric}` must be a whole number, not {x}"));
        }
        by_x.insert(x as i64, v);
    }
    Ok(by_x.into_iter().map(|(x, v)| (x as f64, v)).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::program::Format;

    fn spec(x: XUnit) -> MetricsSpec {
        MetricsSpec {
            format: Format::Csv,
            path: "m.csv".into(),
            test_path: None,
            x,
            x_column: None,
            columns: BTreeMap::from([("episode_return".into(), "r".into())]),
        }
    }

    #[test]
    fn global_steps_become_episode_lengths_and_tests_find_their_episode() {
        let mut p = Points::default();
        for (x, r) in [(199.0, -1500.0), (399.0, -1200.0), (599.0, -900.0)] {
            p.push("episode_return", x, r);
        }
        p.push("test_return", 450.0, -1000.0);
        let r = records(&p, &spec(XUnit::GlobalStep)).unwrap();
        let steps: Vec<usize> = r.episodes.iter().map(|e| e.steps).collect();
        assert_eq!(steps, [199, 200, 200]);
        assert_eq!(r.episodes.iter().map(|e| e.steps).sum::<usize>(), 599, "cumulative steps are x");
        assert_eq!(r.episodes[2].running_mean_100, -1200.0);
        assert_eq!((r.tests[0].episode, r.tests[0].mean), (2, -1000.0));
        assert!(r.tests[0].std.is_nan());
        assert!(r.failure.is_none());
    }

    #[test]
    fn episodes_by_number_repeats_keep_the_last_and_bad_x_is_refused() {
        let mut p = Points::default();
        for (x, r) in [(2.0, -3.0), (1.0, -5.0), (2.0, -2.0)] {
            p.push("episode_return", x, r);
        }
        let r = records(&p, &spec(XUnit::Episode)).unwrap();
        let got: Vec<(usize, f64)> = r.episodes.iter().map(|e| (e.episode, e.ret)).collect();
        assert_eq!(got, [(1, -5.0), (2, -2.0)]);
        p.push("episode_return", 2.5, 0.0);
        assert!(records(&p, &spec(XUnit::Episode)).unwrap_err().contains("whole number"));
        assert!(records(&Points::default(), &spec(XUnit::Episode)).unwrap_err().contains("no `r` values"));
    }
}
