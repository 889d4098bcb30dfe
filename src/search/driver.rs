//! Running a search, rung by rung: train the rung's runs (those not stored
//! yet, a promoted one continuing its shorter self), score each on its tuning
//! seeds, promote the best 1/η, and at the end re-run the chosen
//! configurations on the held-out seeds. Every decision is recomputed from
//! the stored runs, so a search started again — after a kill, or by a second
//! user — reaches the same decisions and trains only what is missing.
//! `search.json` in the folder records the decisions and the budget.

use super::continuation;
use super::halving::{self, Decision};
use super::objective;
use super::plan::{Role, SearchPlan};
use super::{pbt, tpe, Space};
use crate::exec::{self, Summary};
use crate::spec::sweep::{PlannedRun, Sweep};
use crate::store;
use crate::{checkpoint, rng, Error};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The decisions of a search folder.
pub const SEARCH_JSON: &str = "search.json";

/// Bootstrap resamples behind each promotion's interval.
const REPS: usize = 2000;

/// The generator stream of TPE's proposals (one per round), apart from the Sobol scramble's.
const TPE_STREAM: u64 = 1 << 32;

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// What `search.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// Every rung decided so far.
    pub rungs: Vec<Rung>,
    /// The configurations chosen for the held-out seeds (once the last rung is decided).
    pub chosen: Vec<usize>,
    /// The held-out seeds.
    pub final_seeds: Vec<u64>,
    /// What the search cost, and what the same space as a grid would have.
    pub budget: Budget,
    /// Population-Based Training's generations, each member's standing at its end.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub generations: Vec<pbt::Generation>,
}

/// One rung's decisions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Rung {
    /// A TPE search's round (0, the Sobol points, is the whole of any other search).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub round: usize,
    /// 0 for the smallest budget.
    pub rung: usize,
    /// Its budget, in episodes (or the program's budget unit).
    pub episodes: usize,
    /// Configurations it promotes (or, at the last rung, chooses).
    pub keep: usize,
    /// Each scored configuration, best first.
    pub decisions: Vec<Scored>,
    /// Configurations with a failed run, or no score: stopped, with why.
    pub unscored: Vec<Unscored>,
}

/// A decision with the configuration's label.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scored {
    /// The configuration's label.
    pub label: String,
    #[serde(flatten)]
    pub decision: Decision,
}

/// A configuration that could not be scored at a rung.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Unscored {
    pub config: usize,
    pub label: String,
    pub reason: String,
}

/// Environment steps and training time, from the stored runs.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Budget {
    /// Training episodes of the tuning runs (each configuration's highest rung, with continuation;
    /// every rung's run of a program, which restarts).
    pub tuning_episodes: usize,
    /// Their environment steps.
    pub tuning_env_steps: u64,
    /// Seconds the tuning runs trained (each continued run counts its own part).
    pub tuning_cpu_s: f64,
    /// Episodes of the same configurations and tuning seeds as a full grid at the largest budget
    /// (for a budget in timesteps, at the tuning runs' steps per episode).
    pub grid_episodes: usize,
    /// Its environment steps (for a budget in episodes, at the tuning runs' steps per episode).
    pub grid_env_steps: u64,
    /// Episodes, environment steps and seconds of the held-out runs.
    pub final_episodes: usize,
    pub final_env_steps: u64,
    pub final_cpu_s: f64,
}

/// What a search did.
pub struct Outcome {
    /// The record, as written to search.json.
    pub record: Record,
    /// The sum of each step's executor summary.
    pub summary: Summary,
}

/// Plans a TPE search's later rounds: the sweep with its proposed points (of
/// the unit cube, in the order proposed) after its Sobol points.
pub type Extend<'a> = dyn FnMut(&[Vec<f64>]) -> Result<Sweep, Error> + 'a;

/// Runs (or continues) the search of `sweep` (read from `path`, whose text
/// is `source`) in `out` on this machine.
pub fn run(sweep: &Sweep, source: &str, path: &Path, out: &Path, options: &exec::Options) -> Result<Outcome, Error> {
    let mut total = Summary::default();
    let mut extend = |points: &[Vec<f64>]| crate::spec::sweep::parse_with_proposals(source, path, points);
    let record = run_with(sweep, out, &mut extend, &mut |now| step(now, source, out, options, &mut total))?;
    Ok(Outcome { record, summary: total })
}

/// Runs (or continues) the search of `sweep` in `out`, each rung's runs
/// trained by `train` — given the plan so far (the sweep with every run
/// planned until now), it trains what of it is missing and returns once the
/// rung is over (this machine's workers, or a Slurm job array it follows).
/// A TPE search's later rounds are planned by `extend`.
pub fn run_with(
    sweep: &Sweep,
    out: &Path,
    extend: &mut Extend<'_>,
    train: &mut dyn FnMut(&Sweep) -> Result<(), Error>,
) -> Result<Record, Error> {
    let mut sweep = sweep.clone();
    let mut planned: Vec<PlannedRun> = Vec::new();
    let mut record = Record {
        rungs: Vec::new(),
        chosen: Vec::new(),
        final_seeds: sweep.search.as_ref().expect("a search sweep").final_seeds.clone(),
        budget: Budget::default(),
        generations: Vec::new(),
    };
    if sweep.search.as_ref().is_some_and(|p| p.pbt.is_some()) {
        return population(&sweep, out, record, train);
    }
    // Each round is one ladder over the configurations it adds: the whole search, or a TPE round.
    let (mut first, mut proposals) = (0, Vec::new());
    for round in 0.. {
        let plan = sweep.search.as_ref().expect("a search sweep");
        let bracket: Vec<usize> = (first..plan.configs.len()).collect();
        let chosen = ladder(&sweep, out, round, bracket, &mut planned, &mut record, train)?;
        first = plan.configs.len();
        let points = plan.configs.iter().filter(|c| c.grid == plan.configs[0].grid).count();
        let Some(tpe) = plan.tpe.filter(|t| points < t.points) else {
            record.chosen = if round == 0 { chosen } else { best_at_the_top(plan, &record) };
            break;
        };
        let batch = tpe.settings.batch.min(tpe.points - points);
        let fresh = proposals_for(plan, &record, round + 1, batch);
        if fresh.is_empty() {
            eprintln!("rlsweep: TPE proposes only points the search has tried; it ends at {points} points");
            record.chosen = best_at_the_top(plan, &record);
            break;
        }
        proposals.extend(fresh);
        sweep = extend(&proposals)?;
    }
    let plan = sweep.search.as_ref().expect("a search sweep");
    planned.extend(plan.final_runs(&record.chosen));
    train(&Sweep { runs: planned.clone(), ..sweep.clone() })?;
    record.budget = budget(plan, out, &planned);
    write(out, &record)?;
    Ok(record)
}

/// Population-Based Training ([`pbt`]): each generation's runs trained (an
/// exploiting member's continuing its parent's), scored and recorded, the next
/// generation's members decided; then the best member's schedule replayed on
/// the held-out seeds. `record.chosen` holds the best member's root configuration.
fn population(
    sweep: &Sweep,
    out: &Path,
    mut record: Record,
    train: &mut dyn FnMut(&Sweep) -> Result<(), Error>,
) -> Result<Record, Error> {
    let plan = sweep.search.as_ref().expect("a search sweep");
    let interval = plan.pbt.as_ref().expect("a PBT search").interval;
    let generations = plan.schedule.max_episodes / interval;
    let mut planned: Vec<PlannedRun> = Vec::new();
    let mut members: Vec<(Option<usize>, pbt::Member)> = pbt::founders(plan).into_iter().map(|m| (None, m)).collect();
    let mut before: Vec<pbt::Member> = Vec::new();
    for g in 0..generations {
        for (m, (parent, state)) in members.iter().enumerate() {
            for &seed in &plan.tuning_seeds {
                let to = pbt::run(plan, m, state, seed, g);
                if g > 0 {
                    let p = parent.unwrap_or(m);
                    hand_over_one(out, &pbt::run(plan, p, &before[p], seed, g - 1), &to)?;
                }
                if !planned.iter().any(|r| r.id == to.id) {
                    planned.push(to);
                }
            }
        }
        train(&Sweep { runs: planned.clone(), ..sweep.clone() })?;
        let standings = pbt::standings(plan, out, g, &members);
        if standings.members.iter().all(|s| s.score.is_none()) {
            let message = "no member could be scored (check the runs' failures)".to_owned();
            return Err(Error::SearchEnded { dir: out.to_path_buf(), rung: g, message });
        }
        // The previous generation's checkpoints have been handed over.
        for run in planned.iter().filter(|r| r.role == Some(Role::Rung { rung: g.wrapping_sub(1) })) {
            let _ = std::fs::remove_dir_all(store::kept_dir(out, &run.id));
        }
        before = members.iter().map(|(_, s)| s.clone()).collect();
        if g + 1 < generations {
            members = pbt::next(plan, &standings, g);
        }
        record.generations.push(standings);
        record.budget = pbt_budget(plan, out, &planned, interval);
        write(out, &record)?;
    }
    let last = record.generations.last().expect("at least one generation");
    let best = pbt::best(last).expect("a scored member").state.clone();
    record.chosen = vec![best.root];
    planned.extend(pbt::replay(plan, &best));
    train(&Sweep { runs: planned.clone(), ..sweep.clone() })?;
    record.budget = pbt_budget(plan, out, &planned, interval);
    write(out, &record)?;
    Ok(record)
}

/// PBT's budget: every distinct tuning run trained `interval` episodes of its own (the rest
/// it continued); the held-out runs whole.
fn pbt_budget(plan: &SearchPlan, out: &Path, planned: &[PlannedRun], interval: usize) -> Budget {
    let mut b = Budget { grid_episodes: plan.grid_budget(), ..Budget::default() };
    for run in planned {
        let (episodes, steps, seconds) = cost(out, &run.id);
        match run.role {
            Some(Role::Rung { rung }) => {
                let text = std::fs::read_to_string(store::run_dir(out, &run.id).join(store::EPISODES_CSV));
                let own = |l: &&str| {
                    l.split(',').next().and_then(|e| e.parse::<usize>().ok()).is_some_and(|e| e > rung * interval)
                };
                let text = text.unwrap_or_default();
                let rows: Vec<&str> = text.lines().skip(1).filter(own).collect();
                b.tuning_episodes += rows.len();
                b.tuning_env_steps += rows.iter().filter_map(|l| l.split(',').nth(1)?.parse::<u64>().ok()).sum::<u64>();
                b.tuning_cpu_s += seconds;
            }
            Some(Role::Final) => {
                b.final_episodes += episodes;
                b.final_env_steps += steps;
                b.final_cpu_s += seconds;
            }
            None => {}
        }
    }
    let per_episode = b.tuning_env_steps as f64 / b.tuning_episodes.max(1) as f64;
    b.grid_env_steps = (b.grid_episodes as f64 * per_episode) as u64;
    b
}

/// Successive halving of the configurations `alive` of round `round`: each
/// rung's runs trained, decided and recorded; returns those the last rung chooses.
fn ladder(
    sweep: &Sweep,
    out: &Path,
    round: usize,
    mut alive: Vec<usize>,
    planned: &mut Vec<PlannedRun>,
    record: &mut Record,
    train: &mut dyn FnMut(&Sweep) -> Result<(), Error>,
) -> Result<Vec<usize>, Error> {
    let plan = sweep.search.as_ref().expect("a search sweep");
    let rungs = plan.rungs();
    let survivors = plan.schedule.survivors(alive.len());
    for (r, &episodes) in rungs.iter().enumerate() {
        let runs = plan.rung_runs(r, &alive);
        if r > 0 {
            hand_over(plan, out, r, &alive)?;
        }
        planned.extend(runs.iter().cloned());
        train(&Sweep { runs: planned.clone(), ..sweep.clone() })?;
        let keep = if r + 1 == rungs.len() { plan.top } else { survivors[r + 1] };
        let rung = decide(plan, out, round, r, episodes, &alive, keep)?;
        alive = rung.decisions.iter().filter(|d| d.decision.promoted).map(|d| d.decision.config).collect();
        prune(plan, out, r, &alive, planned);
        record.rungs.push(rung);
        record.budget = budget(plan, out, planned);
        write(out, record)?;
    }
    Ok(alive)
}

/// The configurations of every round scored at the last rung, best first
/// (the aggregate, then its interval's lower end, then the number), the first `plan.top`.
fn best_at_the_top(plan: &SearchPlan, record: &Record) -> Vec<usize> {
    let mut top: Vec<&Decision> = record
        .rungs
        .iter()
        .filter(|r| r.rung + 1 == plan.rungs().len())
        .flat_map(|r| r.decisions.iter().map(|d| &d.decision))
        .collect();
    top.sort_by(|a, b| {
        (b.estimate.value.total_cmp(&a.estimate.value))
            .then(b.estimate.low.total_cmp(&a.estimate.low))
            .then(a.config.cmp(&b.config))
    });
    top.iter().take(plan.top).map(|d| d.config).collect()
}

/// Round `round`'s `n` TPE proposals (points of the unit cube), from every
/// configuration scored so far — ranked by the highest rung it reached, then
/// its aggregate there (as Optuna ranks pruned trials below complete ones) —
/// and the search's seed; points already planned are left out.
fn proposals_for(plan: &SearchPlan, record: &Record, round: usize, n: usize) -> Vec<Vec<f64>> {
    let space = Space { params: plan.params.iter().map(|p| (p.name.clone(), p.distribution.clone())).collect() };
    let point = |c: usize| -> Vec<f64> {
        let values = &plan.configs[c].values;
        space.params.iter().zip(values).map(|((_, d), (_, v))| tpe::quantile(d, v).unwrap_or(0.5)).collect()
    };
    let mut reached: std::collections::BTreeMap<usize, (usize, f64, f64)> = Default::default();
    for r in &record.rungs {
        for d in &r.decisions {
            let e = &d.decision.estimate;
            reached.insert(d.decision.config, (r.rung, e.value, e.low));
        }
    }
    let mut ranked: Vec<(usize, (usize, f64, f64))> = reached.into_iter().collect();
    ranked.sort_by(|(a, x), (b, y)| y.0.cmp(&x.0).then(y.1.total_cmp(&x.1)).then(y.2.total_cmp(&x.2)).then(a.cmp(b)));
    let ranked: Vec<(usize, Vec<f64>)> = ranked.into_iter().map(|(c, _)| (c, point(c))).collect();
    let settings = plan.tpe.expect("a TPE search").settings;
    let mut rng = rng::seeded(plan.seed);
    rng.set_stream(TPE_STREAM | round as u64);
    let tried: Vec<Vec<serde_json::Value>> =
        plan.configs.iter().map(|c| c.values.iter().map(|(_, v)| v.clone()).collect()).collect();
    let mut fresh: Vec<Vec<f64>> = Vec::new();
    for u in tpe::propose(&space, &ranked, n, &settings, &mut rng) {
        let values: Vec<serde_json::Value> = space.params.iter().zip(&u).map(|((_, d), &u)| d.at(u)).collect();
        let seen = |p: &Vec<f64>| space.params.iter().zip(p).map(|((_, d), &u)| d.at(u)).collect::<Vec<_>>() == values;
        if !tried.contains(&values) && !fresh.iter().any(seen) {
            fresh.push(u);
        }
    }
    fresh
}

/// Trains what is missing of `now` (the plan so far, written as the folder's plan.json) here.
fn step(now: &Sweep, source: &str, out: &Path, options: &exec::Options, total: &mut Summary) -> Result<(), Error> {
    let s = exec::run_sweep(now, source, out, options)?;
    total.total = s.total;
    total.skipped += s.skipped;
    total.completed += s.completed;
    total.failed.extend(s.failed);
    total.checkpointed += s.checkpointed;
    total.stale.extend(s.stale);
    total.run_seconds += s.run_seconds;
    total.wall_seconds += s.wall_seconds;
    if s.interrupted {
        return Err(Error::Stopped { done: total.completed, checkpointed: total.checkpointed });
    }
    Ok(())
}

/// Gives each promoted run of rung `r` that has not started the last
/// checkpoint of its run at rung `r − 1`, addressed to it; without one (not
/// kept, or refused) the run trains from its first episode, to the same bytes.
fn hand_over(plan: &SearchPlan, out: &Path, r: usize, alive: &[usize]) -> Result<(), Error> {
    let (budget, before) = (plan.rungs()[r], plan.rungs()[r - 1]);
    for &c in alive {
        for &seed in &plan.tuning_seeds {
            let to = plan.run(c, seed, budget, Role::Rung { rung: r });
            hand_over_one(out, &plan.run(c, seed, before, Role::Rung { rung: r - 1 }), &to)?;
        }
    }
    Ok(())
}

/// Gives run `to`, if it has not started, the kept last checkpoint of `from`
/// addressed to it; without one (not kept, or refused) `to` trains from its first episode.
fn hand_over_one(out: &Path, from: &PlannedRun, to: &PlannedRun) -> Result<(), Error> {
    let partial = store::partial_dir(out, &to.id);
    if store::is_complete(out, &to.id) || checkpoint::episode_in(&partial).is_some() {
        return Ok(());
    }
    let Some(bytes) = store::kept_checkpoint(out, &from.id) else { return Ok(()) };
    match continuation(&bytes, &from.spec, &to.spec) {
        Ok(bytes) => {
            std::fs::create_dir_all(&partial).map_err(|source| Error::Io { path: partial.clone(), source })?;
            checkpoint::write(&partial, &bytes).map(drop)
        }
        Err(e) => {
            eprintln!("rlsweep: {} seed {} trains from its start: {e}", to.config, to.seed);
            Ok(())
        }
    }
}

/// Removes the kept checkpoints no later rung continues from, once rung `r`
/// is decided: all but those of rung `r`'s runs of the promoted `alive`
/// (a stopped configuration's, and those the rung's runs have continued).
fn prune(plan: &SearchPlan, out: &Path, r: usize, alive: &[usize], planned: &[PlannedRun]) {
    for run in planned {
        let Some(Role::Rung { rung }) = run.role else { continue };
        let config = plan.configs.iter().position(|c| c.label == run.config);
        if rung != r || !config.is_some_and(|c| alive.contains(&c)) {
            let _ = std::fs::remove_dir_all(store::kept_dir(out, &run.id));
        }
    }
}

/// Scores the configurations `alive` at rung `r` and promotes `keep`.
fn decide(
    plan: &SearchPlan,
    out: &Path,
    round: usize,
    r: usize,
    episodes: usize,
    alive: &[usize],
    keep: usize,
) -> Result<Rung, Error> {
    let mut scores = Vec::new();
    let mut unscored = Vec::new();
    for &c in alive {
        let label = plan.configs[c].label.clone();
        let seeds: Result<Vec<f64>, String> = plan
            .tuning_seeds
            .iter()
            .map(|&seed| {
                let run = plan.run(c, seed, episodes, Role::Rung { rung: r });
                objective::score(plan, out, &run).map_err(|why| format!("seed {seed}: {why}"))
            })
            .collect();
        match seeds {
            Ok(x) => scores.push((c, x)),
            Err(reason) => unscored.push(Unscored { config: c, label, reason }),
        }
    }
    let dir = out.to_path_buf();
    if scores.is_empty() {
        let first = unscored.first().map(|u| format!("{}: {}", u.label, u.reason)).unwrap_or_default();
        return Err(Error::SearchEnded {
            dir,
            rung: r,
            message: format!("no configuration could be scored ({} failed; the first: {first})", unscored.len()),
        });
    }
    let mut rng = rng::seeded(plan.seed.wrapping_add(1 + r as u64));
    rng.set_stream(round as u64);
    let decisions = halving::decide(&scores, keep, plan.aggregate, REPS, &mut rng);
    let first = decisions[0].estimate.value;
    if decisions.len() > keep.min(decisions.len()) && decisions.iter().all(|d| d.estimate.value == first) {
        return Err(Error::SearchEnded {
            dir,
            rung: r,
            message: format!(
                "the objective is {first} for every configuration, so it cannot rank them: \
                 check that the runs are tested (test.every_n_episode) and that the objective reads what they log"
            ),
        });
    }
    let decisions =
        decisions.into_iter().map(|d| Scored { label: plan.configs[d.config].label.clone(), decision: d }).collect();
    Ok(Rung { round, rung: r, episodes, keep, decisions, unscored })
}

/// Episodes and environment steps of a stored run's episodes.csv, and its training seconds.
fn cost(out: &Path, id: &str) -> (usize, u64, f64) {
    let Some(info) = store::read_info(out, id) else { return (0, 0, 0.0) };
    let text = std::fs::read_to_string(store::run_dir(out, id).join(store::EPISODES_CSV)).unwrap_or_default();
    let steps: u64 = text.lines().skip(1).filter_map(|l| l.split(',').nth(1)?.parse::<u64>().ok()).sum();
    (text.lines().count().saturating_sub(1), steps, info.duration_s)
}

/// The budget of the runs planned so far.
fn budget(plan: &SearchPlan, out: &Path, planned: &[PlannedRun]) -> Budget {
    let mut b = Budget { grid_episodes: plan.grid_budget(), ..Budget::default() };
    if plan.unit() == "timesteps" {
        b.grid_episodes = 0;
    }
    // Each (configuration, seed)'s highest rung holds every episode it trained; a program
    // restarts at every rung, so each of its runs counts.
    let mut highest: std::collections::BTreeMap<(String, u64), (usize, &PlannedRun)> = Default::default();
    for run in planned {
        match run.role {
            Some(Role::Rung { .. }) if run.spec.program.is_some() => {
                let (episodes, steps, seconds) = cost(out, &run.id);
                b.tuning_episodes += episodes;
                b.tuning_env_steps += steps;
                b.tuning_cpu_s += seconds;
            }
            Some(Role::Rung { rung }) => {
                b.tuning_cpu_s += cost(out, &run.id).2;
                let entry = highest.entry((run.config.clone(), run.seed)).or_insert((rung, run));
                if rung >= entry.0 {
                    *entry = (rung, run);
                }
            }
            Some(Role::Final) => {
                let (episodes, steps, seconds) = cost(out, &run.id);
                b.final_episodes += episodes;
                b.final_env_steps += steps;
                b.final_cpu_s += seconds;
            }
            None => {}
        }
    }
    for (_, run) in highest.values() {
        let (episodes, steps, _) = cost(out, &run.id);
        b.tuning_episodes += episodes;
        b.tuning_env_steps += steps;
    }
    // The grid's cost in the budget's own unit, the other at the tuning runs' steps per episode.
    let per_episode = b.tuning_env_steps as f64 / b.tuning_episodes.max(1) as f64;
    if plan.unit() == "timesteps" {
        b.grid_env_steps = plan.grid_budget() as u64;
        b.grid_episodes = if per_episode > 0.0 { (b.grid_env_steps as f64 / per_episode) as usize } else { 0 };
    } else {
        b.grid_env_steps = (b.grid_episodes as f64 * per_episode) as u64;
    }
    b
}

fn write(out: &Path, record: &Record) -> Result<(), Error> {
    let mut text = serde_json::to_string_pretty(record).expect("a search record serialises");
    text.push('\n');
    store::write_atomic(&out.join(SEARCH_JSON), text.as_bytes())
}

/// The record of a search folder, if it has one.
pub fn read(out: &Path) -> Option<Record> {
    serde_json::from_str(&std::fs::read_to_string(out.join(SEARCH_JSON)).ok()?).ok()
}
