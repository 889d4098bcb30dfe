//! Environments against gymnasium 1.4.0 step-by-step traces (`tests/data/`,
//! copied from `shared/ref/`), plus hand-checked cases the traces do not cover.

use rlsweep::envs::{self, Env, EnvId, MountainCarContinuous, Pendulum, PendulumVersion};
use rlsweep::rng;

const TOL: f64 = 1e-5;

/// A trace file: header values, and rows of (t, observation, reward, terminated, truncated).
struct Trace {
    initial_state: Vec<f64>,
    initial_obs: Vec<f64>,
    actions: Vec<f32>,
    max_episode_steps: usize,
    rows: Vec<(usize, Vec<f64>, f64, bool, bool)>,
}

fn header_value<'a>(text: &'a str, key: &str) -> &'a str {
    text.lines()
        .find_map(|l| l.strip_prefix(&format!("# {key}: ")))
        .unwrap_or_else(|| panic!("trace header has no `{key}`"))
}

fn floats(s: &str) -> Vec<f64> {
    s.split(',').map(|x| x.trim().parse().unwrap()).collect()
}

fn load(name: &str) -> Trace {
    let path = format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let first = text.lines().next().unwrap();
    let max_episode_steps =
        first.split_whitespace().find_map(|w| w.strip_prefix("max_episode_steps=")).unwrap().parse().unwrap();
    let mut rows = Vec::new();
    for line in text.lines().filter(|l| !l.starts_with('#') && !l.starts_with("t,")) {
        let cells: Vec<&str> = line.split(',').collect();
        let n = cells.len();
        let obs = cells[1..n - 3].iter().map(|c| c.parse().unwrap()).collect();
        let flag = |c: &str| match c {
            "True" => true,
            "False" => false,
            other => panic!("bad flag {other}"),
        };
        rows.push((
            cells[0].parse().unwrap(),
            obs,
            cells[n - 3].parse().unwrap(),
            flag(cells[n - 2]),
            flag(cells[n - 1]),
        ));
    }
    Trace {
        initial_state: floats(header_value(&text, "initial state used")),
        initial_obs: floats(header_value(&text, "initial obs")),
        actions: floats(header_value(&text, "actions")).into_iter().map(|a| a as f32).collect(),
        max_episode_steps,
        rows,
    }
}

fn assert_close(what: &str, t: usize, ours: f64, theirs: f64) {
    assert!((ours - theirs).abs() <= TOL, "{what} at t={t}: ours {ours}, gymnasium {theirs}");
}

fn replay(env: &mut dyn Env, initial_obs: Vec<f32>, trace: &Trace) {
    for (i, (&ours, &theirs)) in initial_obs.iter().zip(&trace.initial_obs).enumerate() {
        assert_close(&format!("initial obs[{i}]"), 0, f64::from(ours), theirs);
    }
    assert_eq!(trace.rows.len(), trace.actions.len());
    for ((t, obs, reward, terminated, truncated), action) in trace.rows.iter().zip(&trace.actions) {
        let step = env.step(&[*action]);
        for (i, (&ours, &theirs)) in step.observation.iter().zip(obs).enumerate() {
            assert_close(&format!("obs[{i}]"), *t, f64::from(ours), theirs);
        }
        assert_close("reward", *t, step.reward, *reward);
        assert_eq!(step.terminated, *terminated, "terminated at t={t}");
        assert_eq!(step.truncated, *truncated, "truncated at t={t}");
    }
}

#[test]
fn pendulum_v1_matches_gymnasium_trace() {
    let trace = load("trace_pendulum.csv");
    assert_eq!(trace.rows.len(), 300);
    // The trace must exercise what it is meant to: the ±8 clip and out-of-range actions.
    assert!(trace.rows.iter().any(|r| r.1[2].abs() == 8.0), "trace never hits the θ̇ clip");
    assert!(trace.actions.iter().any(|a| a.abs() > 2.0), "trace never clips an action");
    let mut env = Pendulum::new(PendulumVersion::V1, trace.max_episode_steps);
    let obs = env.reset_to(trace.initial_state[0], trace.initial_state[1]);
    replay(&mut env, obs, &trace);
}

#[test]
fn mountain_car_matches_gymnasium_trace_to_the_goal() {
    let trace = load("trace_mcc_goal.csv");
    assert_eq!(trace.rows.len(), 106);
    assert!(trace.rows.last().unwrap().3, "trace ends at the goal");
    let mut env = MountainCarContinuous::new(trace.max_episode_steps);
    let obs = env.reset_to(trace.initial_state[0], trace.initial_state[1]);
    replay(&mut env, obs, &trace);
}

#[test]
fn pendulum_v0_integrates_before_clipping() {
    // θ = 0, θ̇ = 7.9, u = 2: θ̇' = 7.9 + (−15·sin(π) + 3·2)·0.05 = 8.2 (before the clip).
    // v0: θ' = 0 + 8.2·0.05 = 0.41, then θ̇ clipped to 8.
    // v1: θ̇ clipped to 8 first, so θ' = 8·0.05 = 0.40.
    // Reward (both): −(0² + 0.1·7.9² + 0.001·2²) = −6.245.
    let mut v0 = Pendulum::new(PendulumVersion::V0, 200);
    v0.reset_to(0.0, 7.9);
    let s0 = v0.step(&[2.0]);
    let (th0, thdot0) = v0.state();
    assert!((th0 - 0.41).abs() < 1e-12, "v0 θ' = {th0}");
    assert_eq!(thdot0, 8.0);
    assert!((s0.reward + 6.245).abs() < 1e-12, "v0 reward {}", s0.reward);

    let mut v1 = Pendulum::new(PendulumVersion::V1, 200);
    v1.reset_to(0.0, 7.9);
    let s1 = v1.step(&[2.0]);
    let (th1, thdot1) = v1.state();
    assert!((th1 - 0.40).abs() < 1e-12, "v1 θ' = {th1}");
    assert_eq!(thdot1, 8.0);
    assert!((s1.reward + 6.245).abs() < 1e-6, "v1 reward {}", s1.reward);
}

#[test]
fn pendulum_clips_the_torque_in_dynamics_and_reward() {
    // From rest at the top, u = 5 acts as u = 2: θ̇' = 3·2·0.05 = 0.3; cost uses u = 2.
    for version in [PendulumVersion::V0, PendulumVersion::V1] {
        let mut env = Pendulum::new(version, 200);
        env.reset_to(0.0, 0.0);
        let step = env.step(&[5.0]);
        assert!((env.state().1 - 0.3).abs() < 1e-6, "{version:?}");
        assert!((step.reward + 0.004).abs() < 1e-9, "{version:?}: {}", step.reward);
    }
}

#[test]
fn mountain_car_clips_force_but_charges_the_unclipped_action() {
    let mut clipped = MountainCarContinuous::new(999);
    let mut unit = MountainCarContinuous::new(999);
    clipped.reset_to(-0.5, 0.0);
    unit.reset_to(-0.5, 0.0);
    let a = clipped.step(&[3.0]);
    let b = unit.step(&[1.0]);
    assert_eq!(a.observation, b.observation, "force is clipped to 1");
    assert!((a.reward + 0.9).abs() < 1e-12, "reward −0.1·3² = −0.9, got {}", a.reward);
    assert!((b.reward + 0.1).abs() < 1e-12);
}

#[test]
fn mountain_car_stops_at_the_left_wall() {
    // At −1.19 moving left at −0.05 the car hits −1.2 and its velocity is zeroed.
    let mut env = MountainCarContinuous::new(999);
    env.reset_to(-1.19, -0.05);
    let step = env.step(&[-1.0]);
    assert!((f64::from(step.observation[0]) + 1.2).abs() < 1e-6);
    assert_eq!(step.observation[1], 0.0);
    assert!(!step.terminated);
}

#[test]
fn time_limit_truncates_without_terminating() {
    let mut env = envs::make(EnvId::PendulumV0, 3);
    env.reset(&mut rng::seeded(1));
    let flags: Vec<(bool, bool)> = (0..4).map(|_| env.step(&[0.0])).map(|s| (s.terminated, s.truncated)).collect();
    assert_eq!(flags, [(false, false), (false, false), (false, true), (false, true)]);
}

#[test]
fn resets_are_reproducible_and_within_bounds() {
    for id in [EnvId::PendulumV0, EnvId::PendulumV1, EnvId::MountainCarContinuousV0] {
        let mut a = envs::make(id, id.default_max_episode_steps());
        let mut b = envs::make(id, id.default_max_episode_steps());
        let (mut ra, mut rb) = (rng::seeded(7), rng::seeded(7));
        for _ in 0..200 {
            let (oa, ob) = (a.reset(&mut ra), b.reset(&mut rb));
            assert_eq!(oa, ob, "{id}");
            match id {
                EnvId::MountainCarContinuousV0 => {
                    assert!((-0.6..=-0.4).contains(&oa[0]) && oa[1] == 0.0, "{id}: {oa:?}");
                }
                _ => {
                    let norm = oa[0].hypot(oa[1]);
                    assert!((norm - 1.0).abs() < 1e-5 && oa[2].abs() <= 1.0, "{id}: {oa:?}");
                }
            }
        }
        assert_ne!(a.reset(&mut rng::seeded(1)), a.reset(&mut rng::seeded(2)), "{id}: seeds differ");
    }
}

#[test]
fn env_ids_round_trip_and_unknown_ids_list_the_choices() {
    for name in EnvId::NAMES {
        let id: EnvId = name.parse().unwrap();
        assert_eq!(id.name(), name);
        assert_eq!(envs::make(id, 10).id(), id);
    }
    let err = "Pendulum-v9".parse::<EnvId>().unwrap_err().to_string();
    assert!(err.contains("Pendulum-v9") && EnvId::NAMES.iter().all(|n| err.contains(n)), "{err}");
}
