//! Exact continuation: a run trained on from the last checkpoint of a shorter
//! run of its configuration writes the bytes it writes from scratch; what is
//! not such a checkpoint is refused.

use rlsweep::checkpoint::{self, Corrupt};
use rlsweep::search::continuation;
use rlsweep::spec::{Algorithm, D4pgNoise, D4pgSpec, ReplayKind, RunSpec, Stage, TestSpec};
use rlsweep::store::{episodes_csv, tests_csv};
use rlsweep::train::{self, Control, Ended, Resume, RunResult};
use std::path::Path;
use std::sync::atomic::AtomicBool;

/// A short Pendulum run that updates from its third episode and tests every two.
fn run(algorithm: Algorithm, replay: ReplayKind, episodes: usize) -> RunSpec {
    let d4pg = D4pgSpec {
        actors: 2,
        v_min: Some(-1500.0),
        v_max: Some(0.0),
        exploration: D4pgNoise::Ou,
        ..Default::default()
    };
    RunSpec {
        algorithm,
        replay,
        seed: 11,
        episodes,
        episode_max_len: 50,
        random_episodes: 2,
        batch_size: 16,
        replay_min_size: 60,
        hidden: vec![32, 32],
        test: TestSpec { every_n_episode: 2, n_tests: 3 },
        d4pg: if algorithm == Algorithm::D4pg { d4pg } else { D4pgSpec::default() },
        ..RunSpec::default()
    }
}

/// Trains `spec` (from `resume` when given), checkpointing its last episode
/// into `dir`; returns the result and the first episode it trained.
fn train_from(spec: &RunSpec, resume: Option<Vec<u8>>, dir: &Path) -> (RunResult, usize) {
    let never = AtomicBool::new(false);
    let resume = resume.map(|bytes| Resume { path: dir.join("handed-over"), bytes });
    let control = Control { stop: &never, checkpoints: Some(dir), resume, checkpoint_last: true };
    let mut first = None;
    match train::train_with(spec, |p| _ = first.get_or_insert(p.episode), control).unwrap() {
        Ended::Finished(result) => (result, first.unwrap_or(spec.episodes + 1)),
        Ended::Stopped { .. } => unreachable!("never stopped"),
    }
}

#[test]
fn a_promoted_run_continues_its_shorter_self_to_the_bytes_of_a_fresh_run() {
    rlsweep::runtime::init();
    for (algorithm, replay) in [
        (Algorithm::Ddpg, ReplayKind::Prioritized),
        (Algorithm::SacAutotune, ReplayKind::Uniform),
        (Algorithm::D4pg, ReplayKind::Prioritized),
    ] {
        let tmp = tempfile::tempdir().unwrap();
        let (short, long) = (run(algorithm, replay, 6), run(algorithm, replay, 12));
        let (rung, longer) = (tmp.path().join("rung"), tmp.path().join("longer"));
        std::fs::create_dir_all(&rung).unwrap();
        std::fs::create_dir_all(&longer).unwrap();
        let (six, _) = train_from(&short, None, &rung);
        let last = std::fs::read(rung.join(checkpoint::FILE)).unwrap();
        let handed = continuation(&last, &short, &long).unwrap();
        let (continued, first) = train_from(&long, Some(handed), &longer);
        assert_eq!(first, 7, "{algorithm}: the longer run trains episodes 7 to 12 only");
        let fresh = train::train(&long, |_| {}).unwrap();
        assert_eq!(episodes_csv(&continued), episodes_csv(&fresh), "{algorithm}: episodes.csv");
        assert_eq!(tests_csv(&continued), tests_csv(&fresh), "{algorithm}: tests.csv");
        assert_eq!(continued, fresh, "{algorithm}: every recorded number");
        assert!(
            episodes_csv(&fresh).starts_with(&episodes_csv(&six)),
            "{algorithm}: the rung is the fresh run's start"
        );
    }
}

/// Population-Based Training's exploit and explore: a member that copies its
/// parent after E episodes and goes on with new settings is the parent's run
/// with a stage at E added to its schedule, continued from the parent's last
/// checkpoint — to the bytes that run writes from scratch.
#[test]
fn a_run_with_new_settings_continues_its_parents_checkpoint_to_the_bytes_of_a_fresh_run() {
    rlsweep::runtime::init();
    let early = Stage { after: 2, critic_lr: Some(3e-4), ..Stage::default() };
    let new = |algorithm: Algorithm, after: usize| Stage {
        after,
        actor_lr: Some(5e-4),
        critic_lr: Some(2e-3),
        soft_target_tau: Some(0.02),
        batch_size: Some(24),
        alpha: (algorithm == Algorithm::Sac).then_some(0.05),
        alpha_lr: (algorithm == Algorithm::SacAutotune).then_some(3e-3),
    };
    for (algorithm, replay) in [
        (Algorithm::Sac, ReplayKind::Uniform),
        (Algorithm::SacAutotune, ReplayKind::Prioritized),
        (Algorithm::Td3, ReplayKind::Uniform),
        (Algorithm::D4pg, ReplayKind::Prioritized),
    ] {
        let tmp = tempfile::tempdir().unwrap();
        let parent = RunSpec { schedule: vec![early.clone()], ..run(algorithm, replay, 6) };
        let dir = tmp.path().join("parent");
        std::fs::create_dir_all(&dir).unwrap();
        let (six, _) = train_from(&parent, None, &dir);
        let last = std::fs::read(dir.join(checkpoint::FILE)).unwrap();
        // The new settings from episode 7 on (the copy's first episode), or from 9 on: the
        // child resumes inside the parent's stage and must keep it until its own.
        for after in [6, 8] {
            let child =
                RunSpec { episodes: 12, schedule: vec![early.clone(), new(algorithm, after)], ..parent.clone() };
            assert!(child.problems().is_empty(), "{algorithm}: {:?}", child.problems());
            let on = tmp.path().join(format!("child-{after}"));
            std::fs::create_dir_all(&on).unwrap();
            let (continued, first) = train_from(&child, Some(continuation(&last, &parent, &child).unwrap()), &on);
            assert_eq!(first, 7, "{algorithm}: the child trains episodes 7 to 12 only");
            let fresh = train::train(&child, |_| {}).unwrap();
            assert_eq!(episodes_csv(&continued), episodes_csv(&fresh), "{algorithm}, after {after}: episodes.csv");
            assert_eq!(tests_csv(&continued), tests_csv(&fresh), "{algorithm}, after {after}: tests.csv");
            assert!(episodes_csv(&fresh).starts_with(&episodes_csv(&six)), "{algorithm}: the parent is the start");
            // The new stage takes effect: without it the same 12 episodes end otherwise.
            let unchanged = train::train(&RunSpec { episodes: 12, ..parent.clone() }, |_| {}).unwrap();
            let head = |r: &RunResult| episodes_csv(r).lines().take(after + 1).collect::<Vec<_>>().join("\n");
            assert_eq!(head(&unchanged), head(&fresh), "{algorithm}: the same until the stage");
            assert_ne!(episodes_csv(&unchanged), episodes_csv(&fresh), "{algorithm}: the stage after {after} acts");
        }
        let plain = train::train(&run(algorithm, replay, 6), |_| {}).unwrap();
        assert_ne!(episodes_csv(&plain), episodes_csv(&six), "{algorithm}: the stage after 2 changes episodes 3–6");
    }
}

#[test]
fn only_a_shorter_runs_own_last_checkpoint_continues_a_run() {
    rlsweep::runtime::init();
    let tmp = tempfile::tempdir().unwrap();
    let (short, long) = (run(Algorithm::Ddpg, ReplayKind::Uniform, 4), run(Algorithm::Ddpg, ReplayKind::Uniform, 8));
    let mut periodic = short.clone();
    periodic.checkpoint.every_n_episodes = 2;
    let (dir, early) = (tmp.path().join("a"), tmp.path().join("b"));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::create_dir_all(&early).unwrap();
    train_from(&short, None, &dir);
    let last = std::fs::read(dir.join(checkpoint::FILE)).unwrap();
    let refused = |bytes: &[u8], from: &RunSpec, to: &RunSpec| match continuation(bytes, from, to) {
        Err(Corrupt(why)) => why,
        Ok(_) => panic!("continued"),
    };
    let other = RunSpec { actor_lr: 3e-4, ..long.clone() };
    assert!(refused(&last, &short, &other).contains("differ in more than their number of episodes"));
    assert!(refused(&last, &long, &short).contains("cannot continue"));
    // Another run's checkpoint, and the same run's before its last episode.
    let seed = RunSpec { seed: 12, ..short.clone() };
    assert!(refused(&last, &seed, &RunSpec { seed: 12, ..long.clone() }).contains("not of run"));
    let never = AtomicBool::new(false);
    let control = Control { stop: &never, checkpoints: Some(&early), resume: None, checkpoint_last: false };
    train::train_with(&periodic, |_| {}, control).unwrap();
    let at_two = std::fs::read(early.join(checkpoint::FILE)).unwrap();
    assert_eq!(checkpoint::decode(&at_two).unwrap().0.episode, 2);
    assert!(refused(&at_two, &periodic, &long).contains("at episode 2"));
    let mut torn = last.clone();
    torn.truncate(last.len() / 2);
    assert!(refused(&torn, &short, &long).contains("SHA-256") || refused(&torn, &short, &long).contains("truncated"));
    // The same length continues to itself: nothing left to train, the same result.
    assert!(continuation(&last, &short, &short).is_ok());
}
