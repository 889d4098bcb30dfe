//! The loop of one run: warm-up, exploration, updates, test phases.
//!
//! For each training episode: reset; during the first `random_episodes` act
//! uniformly at random, afterwards with the agent's exploration; store every
//! transition; once the buffer holds `replay_min_size` transitions, do
//! `n_updates_per_step` updates per environment step. An episode ends at a
//! terminal state or after `episode_max_len` steps; the time limit is not a
//! terminal state for the Bellman target. Every `test.every_n_episode`
//! episodes, a test phase runs `test.n_tests` episodes with the deterministic
//! policy on separate environments, all in lockstep (one batched forward pass
//! per step).

use crate::agents::{self, ActionBounds, Agent, Update};
use crate::envs::{self, Env};
use crate::replay::{self, Batch, Transition};
use crate::rng::{self, Rng, Stream};
use crate::spec::RunSpec;
use crate::Error;
use rand::Rng as _;
use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};

/// One training episode, a row of episodes.csv.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeRecord {
    /// Episode number, from 1.
    pub episode: usize,
    /// Environment steps in the episode.
    pub steps: usize,
    /// Undiscounted return.
    pub ret: f64,
    /// Mean return of the last min(100, episode) episodes.
    pub running_mean_100: f64,
    /// Per-episode means of the agent's update metrics (None: no update this episode).
    pub metrics: Vec<Option<f64>>,
}

/// One test phase, a row of tests.csv: statistics over its episodes' returns.
#[derive(Debug, Clone, PartialEq)]
pub struct TestRecord {
    /// Training episode after which the phase ran.
    pub episode: usize,
    /// Mean return.
    pub mean: f64,
    /// Population standard deviation (ddof = 0) of the returns.
    pub std: f64,
    /// Lowest return.
    pub min: f64,
    /// Highest return.
    pub max: f64,
    /// Mean episode length, in steps.
    pub mean_steps: f64,
}

/// Everything a run produced, complete or not.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// Names of the metric columns of [`EpisodeRecord::metrics`].
    pub metric_names: Vec<&'static str>,
    /// Training episodes, in order.
    pub episodes: Vec<EpisodeRecord>,
    /// Test phases, in order.
    pub tests: Vec<TestRecord>,
    /// `None` when the run completed; otherwise why it stopped early.
    pub failure: Option<String>,
}

/// Where a run is, for progress displays.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    /// Episodes finished.
    pub episode: usize,
    /// Episodes in the run.
    pub episodes: usize,
    /// Return of the last episode.
    pub last_return: f64,
    /// Mean of the last test phase, if one just ran.
    pub test_mean: Option<f64>,
}

/// Trains one run. A non-finite return or loss stops it early with
/// `failure` set; only set-up errors (libtorch refusing to build the agent) are `Err`.
pub fn train(spec: &RunSpec, progress: impl FnMut(Progress)) -> Result<RunResult, Error> {
    let never = AtomicBool::new(false);
    Ok(train_until(spec, progress, &never)?.expect("never stopped"))
}

/// [`train`], abandoned (`Ok(None)`) at the end of the first episode after `stop` is set.
pub fn train_until(
    spec: &RunSpec,
    mut progress: impl FnMut(Progress),
    stop: &AtomicBool,
) -> Result<Option<RunResult>, Error> {
    crate::runtime::flush_denormals();
    let mut env = envs::make(spec.env, spec.episode_max_len);
    let mut test_envs: Vec<Box<dyn Env>> =
        (0..spec.test.n_tests).map(|_| envs::make(spec.env, spec.episode_max_len)).collect();
    let (obs_dim, act_dim) = (env.observation_dim(), env.action_dim());
    let bounds = ActionBounds { low: env.action_low().to_vec(), high: env.action_high().to_vec() };

    let mut env_rng = rng::stream(spec.seed, Stream::Env);
    let mut explore_rng = rng::stream(spec.seed, Stream::Explore);
    let mut replay_rng = rng::stream(spec.seed, Stream::Replay);
    let mut test_rng = rng::stream(spec.seed, Stream::Test);
    let mut update_rng = rng::stream(spec.seed, Stream::Update);
    let mut agent = agents::make(spec, obs_dim, bounds.clone(), &mut rng::stream(spec.seed, Stream::Init))?;
    let mut buffer = replay::make(spec, obs_dim, act_dim);

    let metric_names = agent.metric_names().to_vec();
    let mut result = RunResult { metric_names, episodes: Vec::new(), tests: Vec::new(), failure: None };
    let mut last_100: VecDeque<f64> = VecDeque::with_capacity(100);
    let mut batch = Batch::default();
    let mut update = Update::default();

    for episode in 1..=spec.episodes {
        let mut obs = env.reset(&mut env_rng);
        agent.start_episode();
        let (mut ret, mut steps) = (0.0, 0);
        let mut metric_sums = vec![(0.0, 0usize); result.metric_names.len()];
        loop {
            let action = if episode <= spec.random_episodes {
                uniform_action(&bounds, &mut explore_rng)
            } else {
                agent.explore(&obs, episode, &mut explore_rng)
            };
            let step = env.step(&action);
            buffer.push(Transition {
                obs: &obs,
                action: &action,
                reward: step.reward as f32,
                next_obs: &step.observation,
                done: step.terminated,
            });
            ret += step.reward;
            steps += 1;
            if buffer.len() >= spec.replay_min_size {
                for _ in 0..spec.n_updates_per_step {
                    buffer.sample(spec.batch_size, &mut replay_rng, &mut batch);
                    agent.update(&batch, &mut update_rng, &mut update);
                    buffer.update_priorities(&batch.indices, &update.td_errors);
                    for ((sum, count), m) in metric_sums.iter_mut().zip(&update.metrics) {
                        if let Some(m) = m {
                            *sum += m;
                            *count += 1;
                        }
                    }
                }
            }
            obs = step.observation;
            if step.terminated || step.truncated {
                break;
            }
        }

        if last_100.len() == 100 {
            last_100.pop_front();
        }
        last_100.push_back(ret);
        let metrics: Vec<Option<f64>> =
            metric_sums.iter().map(|&(sum, count)| (count > 0).then(|| sum / count as f64)).collect();
        let non_finite = metrics.iter().flatten().any(|m| !m.is_finite()) || !ret.is_finite();
        result.episodes.push(EpisodeRecord {
            episode,
            steps,
            ret,
            running_mean_100: last_100.iter().sum::<f64>() / last_100.len() as f64,
            metrics,
        });
        if non_finite {
            result.failure = Some(format!("non-finite return or loss in episode {episode}: the run diverged"));
            return Ok(Some(result));
        }

        let mut test_mean = None;
        if episode % spec.test.every_n_episode == 0 {
            let record = test_phase(agent.as_ref(), &mut test_envs, &mut test_rng, episode);
            test_mean = Some(record.mean);
            let finite = record.mean.is_finite();
            result.tests.push(record);
            if !finite {
                result.failure = Some(format!("non-finite test return after episode {episode}: the run diverged"));
                return Ok(Some(result));
            }
        }
        progress(Progress { episode, episodes: spec.episodes, last_return: ret, test_mean });
        if stop.load(Ordering::Relaxed) {
            return Ok(None);
        }
    }
    Ok(Some(result))
}

/// A uniformly random action within the bounds.
fn uniform_action(bounds: &ActionBounds, rng: &mut Rng) -> Vec<f32> {
    bounds.low.iter().zip(&bounds.high).map(|(&lo, &hi)| rng.random_range(lo..=hi)).collect()
}

/// Runs one episode on each of `envs` with the deterministic policy, in lockstep.
fn test_phase(agent: &dyn Agent, envs: &mut [Box<dyn Env>], rng: &mut Rng, episode: usize) -> TestRecord {
    let obs_dim = envs[0].observation_dim();
    let act_dim = envs[0].action_dim();
    let mut obs: Vec<Vec<f32>> = envs.iter_mut().map(|e| e.reset(rng)).collect();
    let mut returns = vec![0.0f64; envs.len()];
    let mut steps = vec![0usize; envs.len()];
    let mut active: Vec<usize> = (0..envs.len()).collect();
    let mut batch = Vec::with_capacity(envs.len() * obs_dim);
    while !active.is_empty() {
        batch.clear();
        for &i in &active {
            batch.extend_from_slice(&obs[i]);
        }
        let actions = agent.act(&batch);
        let mut row = 0;
        active.retain(|&i| {
            let step = envs[i].step(&actions[row * act_dim..(row + 1) * act_dim]);
            row += 1;
            returns[i] += step.reward;
            steps[i] += 1;
            obs[i] = step.observation;
            !(step.terminated || step.truncated)
        });
    }
    let n = returns.len() as f64;
    let mean = returns.iter().sum::<f64>() / n;
    TestRecord {
        episode,
        mean,
        std: (returns.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / n).sqrt(),
        min: returns.iter().copied().fold(f64::INFINITY, f64::min),
        max: returns.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        mean_steps: steps.iter().sum::<usize>() as f64 / n,
    }
}
