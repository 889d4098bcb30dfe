//! The loop of one run: warm-up, exploration, updates, test phases.
//!
//! For each training episode: reset; during the first `random_episodes` act
//! uniformly at random, afterwards with the agent's exploration; store every
//! transition (assembled into n-step ones for D4PG, [`NStep`]); once the
//! buffer holds `replay_min_size` transitions, do `n_updates_per_step`
//! updates per environment step. An episode ends at a terminal state or after
//! `episode_max_len` steps; the time limit is not a terminal state for the
//! Bellman target. Every `test.every_n_episode` episodes, a test phase runs
//! `test.n_tests` episodes with the deterministic policy on separate
//! environments, all in lockstep (one batched forward pass per step).
//!
//! With several actors (D4PG's `actors: K`) the episodes run in rounds of K,
//! one per actor on its own environment and generators, stepped together:
//! each actor steps once, in order, then the updates of that step are done.
//! An actor whose episode ended waits for the round's end.
//!
//! On a pixel run (`observation: pixels`) the environments are seen through
//! their pictures ([`envs::observed`]): an agent step repeats its action
//! `pixels.action_repeat` times (an episode's steps still count each one, and
//! updates follow agent steps), each picture goes once into the replay's store,
//! and transitions refer to their pictures ([`replay::PixelReplay`]).
//!
//! A run can be stopped and checkpointed at any round boundary and resumed
//! from there ([`train_with`]); the resumed run writes the same bytes.

use crate::agents::{self, ActionBounds, Agent, Update};
use crate::checkpoint::{self, Corrupt, Header, StateReader, StateWriter};
use crate::diagnostics::{self, Diagnostics};
use crate::envs::{self, Env};
use crate::replay::{self, Batch, FrameStore, NStep, ReplayBuffer};
use crate::rng::{self, Rng, Stream};
use crate::spec::{self, RunSpec};
use crate::Error;
use rand::Rng as _;
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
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
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunResult {
    /// Names of the metric columns of [`EpisodeRecord::metrics`].
    pub metric_names: Vec<&'static str>,
    /// Training episodes, in order.
    pub episodes: Vec<EpisodeRecord>,
    /// Test phases, in order.
    pub tests: Vec<TestRecord>,
    /// `None` when the run completed; otherwise why it stopped early.
    pub failure: Option<String>,
    /// A program run's stdout and stderr (written as `program.log`, not hashed).
    pub log: Option<String>,
    /// What the run recorded beside its trajectory (D4PG's support and values).
    pub diagnostics: Diagnostics,
}

/// Where a run is, for progress displays.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    /// Episodes finished.
    pub episode: usize,
    /// Episodes in the run (0: not known ahead, as for a program run).
    pub episodes: usize,
    /// Return of the last episode.
    pub last_return: f64,
    /// Mean of the last test phase, if one just ran.
    pub test_mean: Option<f64>,
    /// The updates this process has done so far and the time they took
    /// (`None` for a program run, whose updates rlsweep does not see).
    pub updates: Option<UpdateClock>,
}

/// Gradient updates done by this process and the wall-clock seconds spent
/// on them (each batch's sampling and the priority write-back included), as
/// `cargo xtask bench` times an update: the in-run update rate is their ratio.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct UpdateClock {
    /// Updates done.
    pub updates: u64,
    /// Seconds spent in them.
    pub seconds: f64,
}

impl UpdateClock {
    /// Updates per second (0 before the first).
    pub fn rate(&self) -> f64 {
        if self.seconds > 0.0 {
            self.updates as f64 / self.seconds
        } else {
            0.0
        }
    }
}

/// Trains one run. A non-finite return or loss stops it early with
/// `failure` set; only set-up errors (libtorch refusing to build the agent) are `Err`.
pub fn train(spec: &RunSpec, progress: impl FnMut(Progress)) -> Result<RunResult, Error> {
    let never = AtomicBool::new(false);
    match train_with(spec, progress, Control { stop: &never, checkpoints: None, resume: None, checkpoint_last: false })?
    {
        Ended::Finished(result) => Ok(result),
        Ended::Stopped { .. } => unreachable!("never stopped"),
    }
}

/// How a run is driven from outside: stop requests, checkpoints, resumption.
pub struct Control<'a> {
    /// Set (by a signal handler) to stop at the end of the current episode.
    pub stop: &'a AtomicBool,
    /// Folder for checkpoints (the run's `.partial` folder): written every
    /// `spec.checkpoint.every_n_episodes` episodes and when stopped. `None`: never.
    pub checkpoints: Option<&'a Path>,
    /// A checkpoint (the file's bytes) to continue from.
    pub resume: Option<Resume>,
    /// Also checkpoint the last episode, so a longer run of the same
    /// configuration can continue from it (a search's promotion).
    pub checkpoint_last: bool,
}

/// A checkpoint to continue a run from.
pub struct Resume {
    /// Where it was read (for messages).
    pub path: PathBuf,
    /// The whole file, as [`checkpoint::decode`] takes it.
    pub bytes: Vec<u8>,
}

/// How [`train_with`] ended.
#[derive(Debug)]
pub enum Ended {
    /// Every episode ran, or the run failed (see [`RunResult::failure`]).
    Finished(RunResult),
    /// Stopped at the end of episode `episode` on request; `checkpoint` is the
    /// file written there (`None` without a checkpoint folder).
    Stopped { episode: usize, checkpoint: Option<PathBuf> },
}

/// Everything a run carries from one round of episodes to the next.
struct State {
    /// Each actor's generators, actor 0's the run's own environment and exploration streams.
    actors: Vec<ActorRngs>,
    replay_rng: Rng,
    test_rng: Rng,
    update_rng: Rng,
    agent: Box<dyn Agent>,
    buffer: Box<dyn ReplayBuffer>,
    result: RunResult,
    /// Whether the agent records diagnostics ([`diagnostics::recorded`]).
    diagnosed: bool,
}

/// The generators of one actor: its environment's initial states and its exploration.
struct ActorRngs {
    env: Rng,
    explore: Rng,
}

impl ActorRngs {
    /// Actor `j`'s: the Env and Explore streams of the seed for actor 0, streams of their own for the others.
    fn new(seed: u64, j: usize) -> Self {
        ActorRngs { env: rng::actor_stream(seed, Stream::Env, j), explore: rng::actor_stream(seed, Stream::Explore, j) }
    }
}

impl State {
    fn fresh(spec: &RunSpec, obs_dim: usize, act_dim: usize, bounds: &ActionBounds) -> Result<State, Error> {
        let agent = agents::make(spec, obs_dim, bounds.clone(), &mut rng::stream(spec.seed, Stream::Init));
        let metric_names = agent.metric_names().to_vec();
        Ok(State {
            actors: (0..spec.actors()).map(|j| ActorRngs::new(spec.seed, j)).collect(),
            replay_rng: rng::stream(spec.seed, Stream::Replay),
            test_rng: rng::stream(spec.seed, Stream::Test),
            update_rng: rng::stream(spec.seed, Stream::Update),
            agent,
            buffer: replay::make(spec, obs_dim, act_dim),
            diagnosed: diagnostics::recorded(spec),
            result: RunResult { metric_names, ..RunResult::default() },
        })
    }

    /// Actor 0's generators and the learner's, in the checkpoint's order.
    fn rngs(&self) -> [&Rng; 5] {
        let first = &self.actors[0];
        [&first.env, &first.explore, &self.replay_rng, &self.test_rng, &self.update_rng]
    }

    fn save(&self) -> StateWriter {
        let mut w = StateWriter::default();
        w.section("generators");
        self.rngs().into_iter().for_each(|r| w.rng(r));
        if self.actors.len() > 1 {
            w.section("actors");
            self.actors[1..].iter().for_each(|a| [&a.env, &a.explore].into_iter().for_each(|r| w.rng(r)));
        }
        w.section("agent");
        self.agent.save(&mut w);
        w.section("replay");
        self.buffer.save(&mut w);
        w.section("episodes");
        w.u64(self.result.episodes.len() as u64);
        for e in &self.result.episodes {
            w.u64(e.episode as u64);
            w.u64(e.steps as u64);
            w.f64(e.ret);
            w.f64(e.running_mean_100);
            let metrics: Vec<f64> = e.metrics.iter().map(|m| m.unwrap_or(f64::NAN)).collect();
            let present: Vec<f64> = e.metrics.iter().map(|m| if m.is_some() { 1.0 } else { 0.0 }).collect();
            w.f64s(&metrics);
            w.f64s(&present);
        }
        w.section("tests");
        w.u64(self.result.tests.len() as u64);
        for t in &self.result.tests {
            w.u64(t.episode as u64);
            w.f64s(&[t.mean, t.std, t.min, t.max, t.mean_steps]);
        }
        if self.diagnosed {
            self.result.diagnostics.save(&mut w);
        }
        w
    }

    /// Restores a fresh state from `r`, which must hold exactly `episode` episodes.
    fn restore(&mut self, r: &mut StateReader<'_>, episode: usize) -> Result<(), Corrupt> {
        r.section("generators")?;
        self.actors[0].env = r.rng()?;
        self.actors[0].explore = r.rng()?;
        self.replay_rng = r.rng()?;
        self.test_rng = r.rng()?;
        self.update_rng = r.rng()?;
        if self.actors.len() > 1 {
            r.section("actors")?;
            for a in &mut self.actors[1..] {
                a.env = r.rng()?;
                a.explore = r.rng()?;
            }
        }
        r.section("agent")?;
        self.agent.restore(r)?;
        r.section("replay")?;
        self.buffer.restore(r)?;
        r.section("episodes")?;
        let n = r.usize()?;
        if n != episode {
            return Err(Corrupt(format!("{n} episodes recorded, the header says {episode}")));
        }
        let width = self.result.metric_names.len();
        for _ in 0..n {
            let (episode, steps, ret, running_mean_100) = (r.usize()?, r.usize()?, r.f64()?, r.f64()?);
            let (values, present) = (r.f64s()?, r.f64s()?);
            if values.len() != width || present.len() != width {
                return Err(Corrupt(format!("an episode with {} metrics, expected {width}", values.len())));
            }
            let metrics = values.iter().zip(&present).map(|(&v, &p)| (p == 1.0).then_some(v)).collect();
            self.result.episodes.push(EpisodeRecord { episode, steps, ret, running_mean_100, metrics });
        }
        r.section("tests")?;
        for _ in 0..r.usize()? {
            let episode = r.usize()?;
            let v = r.f64s()?;
            let [mean, std, min, max, mean_steps] = v[..] else {
                return Err(Corrupt(format!("a test phase of {} values, expected 5", v.len())));
            };
            self.result.tests.push(TestRecord { episode, mean, std, min, max, mean_steps });
        }
        if self.diagnosed {
            self.result.diagnostics = Diagnostics::restore(r)?;
        }
        Ok(())
    }
}

/// [`train`], driven by `control`: resumed from its checkpoint, checkpointed
/// periodically, stopped at the end of the first episode after `stop` is set.
/// A checkpoint that cannot be restored is reported on stderr and the run
/// starts afresh.
pub fn train_with(spec: &RunSpec, mut progress: impl FnMut(Progress), control: Control<'_>) -> Result<Ended, Error> {
    if let Some(program) = &spec.program {
        return crate::program::run(spec, program, progress, control);
    }
    crate::runtime::flush_denormals();
    let mut envs = vec![envs::observed(spec)];
    let mut test_envs: Vec<Box<dyn Env>> = (0..spec.test.n_tests).map(|_| envs::observed(spec)).collect();
    let (obs_dim, act_dim) = (envs[0].observation_dim(), envs[0].action_dim());
    let bounds = ActionBounds { low: envs[0].action_low().to_vec(), high: envs[0].action_high().to_vec() };
    let run_id = spec::run_id(spec);

    let mut state = State::fresh(spec, obs_dim, act_dim, &bounds)?;
    let mut done = 0;
    if let Some(resume) = &control.resume {
        let restored = checkpoint::decode(&resume.bytes).and_then(|(header, bytes)| {
            if header.run_id != run_id || header.episode > spec.episodes {
                return Err(Corrupt(format!("it is of run {} at episode {}", header.run_id, header.episode)));
            }
            let mut r = checkpoint::reader(bytes);
            state.restore(&mut r, header.episode)?;
            r.finish()?;
            Ok(header.episode)
        });
        match restored {
            Ok(episode) => done = episode,
            Err(why) => {
                eprintln!("rlsweep: ignoring checkpoint {}: {why}; the run starts afresh", resume.path.display());
                state = State::fresh(spec, obs_dim, act_dim, &bounds)?;
            }
        }
    }
    let mut last_100: VecDeque<f64> = state.result.episodes.iter().rev().take(100).rev().map(|e| e.ret).collect();
    let mut batch = Batch::default();
    let mut update = Update::default();
    let mut clock = UpdateClock::default();
    let k = state.actors.len();
    envs.extend((1..k).map(|_| envs::observed(spec)));
    let stored_dim = if spec.pixel_settings().is_some() { replay::REFERENCE_LEN } else { obs_dim };
    let mut windows: Vec<NStep> =
        (0..k).map(|_| NStep::new(spec.n_step(), spec.discount, stored_dim, act_dim)).collect();

    // The settings in force: the schedule's stages up to the episodes done ([`RunSpec::at`]).
    let mut in_force = spec.at(done);
    if !spec.schedule.is_empty() {
        state.agent.retune(&in_force);
    }
    // A round: one episode per actor, all stepped together; k = 1 is one episode at a time.
    for first in (done + 1..=spec.episodes).step_by(k) {
        if spec.schedule.iter().any(|stage| stage.after == first - 1) {
            in_force = spec.at(first - 1);
            state.agent.retune(&in_force);
        }
        let mut lanes: Vec<Lane> = envs
            .iter_mut()
            .zip(&mut state.actors)
            .map(|(env, rngs)| {
                let obs = env.reset(&mut rngs.env);
                let stored = reference(state.buffer.as_mut(), env.as_ref(), true);
                Lane::new(obs, stored, state.result.metric_names.len())
            })
            .collect();
        state.agent.start_episode();
        while lanes.iter().any(|l| l.running) {
            for (j, lane) in lanes.iter_mut().enumerate().filter(|(_, l)| l.running) {
                let (episode, rng) = (first + j, &mut state.actors[j].explore);
                let action = if episode <= spec.random_episodes {
                    uniform_action(&bounds, rng)
                } else {
                    state.agent.explore(&lane.obs, j, episode, rng)
                };
                let step = envs[j].step(&action);
                let buffer = state.buffer.as_mut();
                let reference = reference(buffer, envs[j].as_ref(), false);
                let next = reference.as_ref().map_or(&step.observation[..], |r| &r[..]);
                windows[j].step(lane.stored(), &action, step.reward, next, step.terminated, buffer);
                if step.terminated || step.truncated {
                    windows[j].end_episode(next, buffer);
                    lane.running = false;
                }
                lane.ret += step.reward;
                lane.steps += step.env_steps;
                lane.stepped = true;
                lane.obs = step.observation;
                lane.reference = reference;
            }
            if state.buffer.len() >= spec.replay_min_size {
                let timer = std::time::Instant::now();
                for _ in 0..spec.n_updates_per_step {
                    state.buffer.sample(in_force.batch_size, &mut state.replay_rng, &mut batch);
                    state.agent.update(&batch, &mut state.update_rng, &mut update);
                    state.buffer.update_priorities(&batch.indices, &update.td_errors);
                    // Each update counts in the episodes of the actors that stepped before it.
                    for lane in lanes.iter_mut().filter(|l| l.stepped) {
                        lane.add(&update);
                    }
                }
                clock.updates += spec.n_updates_per_step as u64;
                clock.seconds += timer.elapsed().as_secs_f64();
            }
            lanes.iter_mut().for_each(|l| l.stepped = false);
        }

        for (j, lane) in lanes.into_iter().enumerate() {
            let (episode, ret) = (first + j, lane.ret);
            if last_100.len() == 100 {
                last_100.pop_front();
            }
            last_100.push_back(ret);
            let metrics = lane.metrics();
            if let Some(clipped) = lane.clipped_mass() {
                state.result.diagnostics.push(episode, diagnostics::CLIPPED_MASS, clipped);
            }
            let non_finite = metrics.iter().flatten().any(|m| !m.is_finite()) || !ret.is_finite();
            state.result.episodes.push(EpisodeRecord {
                episode,
                steps: lane.steps,
                ret,
                running_mean_100: last_100.iter().sum::<f64>() / last_100.len() as f64,
                metrics,
            });
            if non_finite {
                state.result.failure =
                    Some(format!("non-finite return or loss in episode {episode}: the run diverged"));
                return Ok(Ended::Finished(state.result));
            }

            let mut test_mean = None;
            if episode % spec.test.every_n_episode == 0 {
                let values_at = state.diagnosed.then_some(spec.discount);
                let (record, values) =
                    test_phase(state.agent.as_ref(), &mut test_envs, &mut state.test_rng, episode, values_at);
                if let Some((q_start, discounted)) = values {
                    state.result.diagnostics.push(episode, diagnostics::TEST_Q_START, q_start);
                    state.result.diagnostics.push(episode, diagnostics::TEST_DISCOUNTED_RETURN, discounted);
                }
                test_mean = Some(record.mean);
                let finite = record.mean.is_finite();
                state.result.tests.push(record);
                if !finite {
                    state.result.failure =
                        Some(format!("non-finite test return after episode {episode}: the run diverged"));
                    return Ok(Ended::Finished(state.result));
                }
            }
            progress(Progress { episode, episodes: spec.episodes, last_return: ret, test_mean, updates: Some(clock) });
        }
        let episode = first + k - 1;
        let last = episode == spec.episodes;
        if last && !control.checkpoint_last {
            break;
        }
        let stop = control.stop.load(Ordering::SeqCst);
        let every = spec.checkpoint.every_n_episodes;
        let due = last || (every > 0 && episode % every == 0);
        let mut written = None;
        if let Some(dir) = control.checkpoints.filter(|_| stop || due) {
            let header = Header { run_id: run_id.clone(), trajectory: spec::TRAJECTORY_VERSION, episode };
            written = Some(checkpoint::write(dir, &checkpoint::encode(&header, state.save()))?);
        }
        if last {
            break;
        }
        if stop {
            return Ok(Ended::Stopped { episode, checkpoint: written });
        }
    }
    Ok(Ended::Finished(state.result))
}

/// On a pixel run, the reference the replay stores for the environment's
/// observation now: its newest picture goes into the replay's store (the first
/// of an episode when `first`). `None` where the observation is stored whole.
fn reference(buffer: &mut dyn ReplayBuffer, env: &dyn Env, first: bool) -> Option<[f32; replay::REFERENCE_LEN]> {
    let (store, picture) = (buffer.frames_mut()?, env.picture()?);
    let id = if first { store.begin_episode(picture) } else { store.push(picture) };
    Some(FrameStore::reference(id))
}

/// One actor's episode in progress.
struct Lane {
    obs: Vec<f32>,
    /// A pixel run's reference to `obs`'s newest picture ([`reference`]).
    reference: Option<[f32; replay::REFERENCE_LEN]>,
    ret: f64,
    steps: usize,
    /// Sum and count of each update metric over the updates of this episode.
    metric_sums: Vec<(f64, usize)>,
    /// Sum and count of the updates' clipped mass (D4PG).
    clipped: (f64, usize),
    running: bool,
    /// Whether it stepped since the last updates.
    stepped: bool,
}

impl Lane {
    fn new(obs: Vec<f32>, reference: Option<[f32; replay::REFERENCE_LEN]>, metrics: usize) -> Self {
        let metric_sums = vec![(0.0, 0); metrics];
        Lane { obs, reference, ret: 0.0, steps: 0, metric_sums, clipped: (0.0, 0), running: true, stepped: false }
    }

    /// `obs` as the replay stores it: its reference on a pixel run, else itself.
    fn stored(&self) -> &[f32] {
        self.reference.as_ref().map_or(&self.obs[..], |r| &r[..])
    }

    /// Counts one update's metrics (and clipped mass) in this episode.
    fn add(&mut self, update: &Update) {
        let clipped = std::iter::once((&mut self.clipped, &update.clipped_mass));
        for ((sum, count), m) in self.metric_sums.iter_mut().zip(&update.metrics).chain(clipped) {
            if let Some(m) = m {
                *sum += m;
                *count += 1;
            }
        }
    }

    /// The episode's mean clipped mass (None: no update reported one).
    fn clipped_mass(&self) -> Option<f64> {
        let (sum, count) = self.clipped;
        (count > 0).then(|| sum / count as f64)
    }

    /// The episode's mean of each metric (None: no update computed it).
    fn metrics(&self) -> Vec<Option<f64>> {
        self.metric_sums.iter().map(|&(sum, count)| (count > 0).then(|| sum / count as f64)).collect()
    }
}

/// A uniformly random action within the bounds.
fn uniform_action(bounds: &ActionBounds, rng: &mut Rng) -> Vec<f32> {
    bounds.low.iter().zip(&bounds.high).map(|(&lo, &hi)| rng.random_range(lo..=hi)).collect()
}

/// Runs one episode on each of `envs` with the deterministic policy, in
/// lockstep. With `values_at` = Some(γ), where the agent gives its critic's
/// values, also the mean Q at the start states and the mean discounted return
/// (γ per agent step).
fn test_phase(
    agent: &dyn Agent,
    envs: &mut [Box<dyn Env>],
    rng: &mut Rng,
    episode: usize,
    values_at: Option<f64>,
) -> (TestRecord, Option<(f64, f64)>) {
    let obs_dim = envs[0].observation_dim();
    let act_dim = envs[0].action_dim();
    let mut obs: Vec<Vec<f32>> = envs.iter_mut().map(|e| e.reset(rng)).collect();
    let q_start = values_at
        .and_then(|_| agent.value(&obs.concat()))
        .map(|q| q.iter().map(|&q| f64::from(q)).sum::<f64>() / q.len() as f64);
    let discount = values_at.unwrap_or(0.0);
    let (mut discounted, mut weight) = (vec![0.0f64; envs.len()], 1.0);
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
            discounted[i] += weight * step.reward;
            steps[i] += step.env_steps;
            obs[i] = step.observation;
            !(step.terminated || step.truncated)
        });
        weight *= discount;
    }
    let n = returns.len() as f64;
    let mean = returns.iter().sum::<f64>() / n;
    let values = q_start.map(|q| (q, discounted.iter().sum::<f64>() / n));
    let record = TestRecord {
        episode,
        mean,
        std: (returns.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / n).sqrt(),
        min: returns.iter().copied().fold(f64::INFINITY, f64::min),
        max: returns.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        mean_steps: steps.iter().sum::<usize>() as f64 / n,
    };
    (record, values)
}
