//! What a search maximises for one run at a budget: the test return of its
//! last K test phases (the report's final return), or the area under its test
//! curve (the mean over every test phase so far, which rewards learning early
//! as well as ending high), and its reading from a stored run's CSVs.

use super::plan::SearchPlan;
use crate::spec::sweep::PlannedRun;
use crate::store::{self, RunState};
use std::path::Path;

/// A search's objective, read from a run's test phases.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Objective {
    /// Mean test return of the last K test phases up to the budget.
    LastTests(usize),
    /// Mean test return over every test phase up to the budget.
    Area,
}

impl Objective {
    /// The objective of a run whose test phases are `tests` (training episode,
    /// mean test return), counting those up to episode `budget`; `None` when
    /// it has fewer phases than it needs, or a non-finite one.
    pub fn of(&self, tests: &[(usize, f64)], budget: usize) -> Option<f64> {
        let upto: Vec<f64> = tests.iter().filter(|(e, _)| *e <= budget).map(|&(_, m)| m).collect();
        let used = match *self {
            Objective::LastTests(k) if k >= 1 && upto.len() >= k => &upto[upto.len() - k..],
            Objective::Area if !upto.is_empty() => &upto[..],
            _ => return None,
        };
        let value = used.iter().sum::<f64>() / used.len() as f64;
        value.is_finite().then_some(value)
    }

    /// Test phases a run needs for the objective to be defined.
    pub fn phases_needed(&self) -> usize {
        match *self {
            Objective::LastTests(k) => k,
            Objective::Area => 1,
        }
    }
}

/// Why a ladder of budgets cannot be judged by `objective` on runs tested
/// every `every` episodes, with `actors` episodes per round: each rung must
/// end on a test phase and a round, and hold the phases the objective reads.
/// `what` names a budget in the messages: `rung of` (halving), `generation ending after` (PBT).
pub fn rung_problems(rungs: &[usize], what: &str, objective: Objective, every: usize, actors: usize) -> Vec<String> {
    let mut problems = Vec::new();
    for &e in rungs {
        if every == 0 || e % every != 0 {
            problems
                .push(format!("a {what} {e} episodes does not end on a test phase (test.every_n_episode is {every})"));
        } else if e / every < objective.phases_needed() {
            problems.push(format!(
                "a {what} {e} episodes holds {} test phase(s); the objective reads {}",
                e / every,
                objective.phases_needed()
            ));
        }
        if actors > 1 && e % actors != 0 {
            problems.push(format!("a {what} {e} episodes is not a whole number of rounds of {actors} actors"));
        }
    }
    problems
}

// Reading the objective of stored runs: the driver decides on it, the report shows it.

/// A run's objective at its budget: on its test phases, or — for a program
/// that logs none — on its training episodes' returns in their place.
pub fn score(plan: &SearchPlan, out: &Path, run: &PlannedRun) -> Result<f64, String> {
    let tests = read_tests(out, &run.id)?;
    // A budget in environment steps ends the program; its curve is read whole.
    let budget = match (&run.spec.program, plan.budget_param.as_deref()) {
        (None, _) => run.spec.episodes,
        (Some(p), Some("episodes")) => {
            p.params.get("episodes").and_then(|e| e.as_u64()).map_or(usize::MAX, |e| e as usize)
        }
        (Some(_), _) => usize::MAX,
    };
    let (points, what) = match tests.is_empty() {
        false => (tests, "test phases"),
        true => (read_returns(out, &run.id)?, "training episodes (the run logs no test phase)"),
    };
    plan.objective.of(&points, budget).ok_or_else(|| format!("no objective: too few or non-finite {what}"))
}

/// A stored run's training episodes (episode, return).
fn read_returns(out: &Path, id: &str) -> Result<Vec<(usize, f64)>, String> {
    let path = store::run_dir(out, id).join(store::EPISODES_CSV);
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    text.lines()
        .skip(1)
        .map(|line| {
            let cells: Vec<&str> = line.split(',').collect();
            let episode = cells.first().and_then(|c| c.parse().ok());
            let ret = cells.get(2).and_then(|c| c.parse().ok());
            episode.zip(ret).ok_or_else(|| format!("{}: bad row `{line}`", path.display()))
        })
        .collect()
}

/// A stored run's test phases (training episode, mean test return), or why not.
pub fn read_tests(out: &Path, id: &str) -> Result<Vec<(usize, f64)>, String> {
    match store::stored(out, id) {
        RunState::Done(_) => {}
        RunState::Failed(info) => return Err(format!("failed: {}", info.reason.unwrap_or_default())),
        other => return Err(format!("not trained ({})", other.name())),
    }
    let path = store::run_dir(out, id).join(store::TESTS_CSV);
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    text.lines()
        .skip(1)
        .map(|line| {
            let mut cells = line.split(',');
            let episode = cells.next().and_then(|c| c.parse().ok());
            let mean = cells.next().and_then(|c| c.parse().ok());
            episode.zip(mean).ok_or_else(|| format!("{}: bad row `{line}`", path.display()))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_objectives_read_the_test_phases_up_to_the_budget() {
        let tests = [(10, -900.0), (20, -500.0), (30, -300.0), (40, -200.0)];
        assert_eq!(Objective::LastTests(2).of(&tests, 40), Some(-250.0));
        assert_eq!(Objective::LastTests(2).of(&tests, 30), Some(-400.0), "phases after the budget are not read");
        assert_eq!(Objective::LastTests(2).of(&tests, 35), Some(-400.0));
        assert_eq!(Objective::Area.of(&tests, 40), Some(-475.0));
        assert_eq!(Objective::Area.of(&tests, 20), Some(-700.0));
        assert_eq!(Objective::LastTests(3).of(&tests, 20), None, "too few phases");
        assert_eq!(Objective::Area.of(&tests, 5), None);
        assert_eq!(Objective::Area.of(&[(10, f64::NAN)], 10), None);
    }

    #[test]
    fn rungs_must_end_on_test_phases_and_rounds() {
        assert!(rung_problems(&[20, 60, 180], "rung of", Objective::LastTests(2), 10, 1).is_empty());
        let p = rung_problems(&[25, 20, 60], "rung of", Objective::LastTests(3), 10, 1);
        assert_eq!(p.len(), 2, "{p:?}");
        assert!(p[0].contains("25 episodes does not end on a test phase"), "{p:?}");
        assert!(p[1].contains("20 episodes holds 2 test phase(s); the objective reads 3"), "{p:?}");
        assert!(rung_problems(&[12], "rung of", Objective::Area, 4, 8)[0].contains("rounds of 8 actors"));
    }
}
