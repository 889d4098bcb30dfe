//! One training run end to end: bit-reproducibility (twice, and beside another
//! run in the same process), run-folder contents, and divergence handling.

use rlsweep::commands;
use rlsweep::spec::{self, Algorithm, ReplayKind, RunSpec, TestSpec};
use rlsweep::store::{self, RunInfo, Status};
use std::path::Path;

/// A run small enough for the default suite (a few seconds), with updates,
/// exploration and test phases all exercised.
fn tiny(seed: u64, replay: ReplayKind) -> RunSpec {
    RunSpec {
        seed,
        replay,
        episodes: 6,
        episode_max_len: 50,
        random_episodes: 2,
        batch_size: 16,
        replay_min_size: 60,
        hidden: vec![32, 32],
        test: TestSpec { every_n_episode: 3, n_tests: 4 },
        ..RunSpec::default()
    }
}

fn csvs(dir: &Path) -> (String, String) {
    let read = |name| std::fs::read_to_string(dir.join(name)).unwrap();
    (read(store::EPISODES_CSV), read(store::TESTS_CSV))
}

fn info(dir: &Path) -> RunInfo {
    serde_json::from_str(&std::fs::read_to_string(dir.join(store::RUN_JSON)).unwrap()).unwrap()
}

#[test]
fn same_spec_twice_gives_identical_csv_bytes() {
    rlsweep::runtime::init();
    for replay in [ReplayKind::Uniform, ReplayKind::Prioritized] {
        let spec = tiny(3, replay);
        let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        let dir_a = commands::train_and_store(&spec, a.path(), rlsweep::store::Existing::Replace, |_| {}).unwrap();
        let dir_b = commands::train_and_store(&spec, b.path(), rlsweep::store::Existing::Replace, |_| {}).unwrap();
        assert_eq!(csvs(&dir_a), csvs(&dir_b), "{replay}");
        assert_eq!(info(&dir_a).sha256, info(&dir_b).sha256);
    }
}

/// The training loop hands every batch's TD errors back to a prioritized
/// buffer. With α = 0 every priority stays 1 (uniform sampling, unit
/// weights) — exactly what a buffer that never hears of its TD errors does —
/// so with the default α the trajectory must differ from it.
#[test]
fn td_errors_reach_the_prioritized_buffer() {
    rlsweep::runtime::init();
    let returns = |alpha: f64| {
        let mut spec = tiny(4, ReplayKind::Prioritized);
        spec.prioritized.alpha = alpha;
        let result = rlsweep::train::train(&spec, |_| {}).unwrap();
        result.episodes.iter().map(|e| e.ret).collect::<Vec<f64>>()
    };
    assert_ne!(returns(0.6), returns(0.0), "the priorities never changed sampling");
}

#[test]
fn every_algorithm_is_bit_reproducible_and_writes_its_metrics() {
    rlsweep::runtime::init();
    let columns = [
        (Algorithm::Ddpg, "critic_loss,actor_loss"),
        (Algorithm::Td3, "critic_loss,actor_loss"),
        (Algorithm::Sac, "critic_loss,actor_loss,alpha,entropy"),
        (Algorithm::SacAutotune, "critic_loss,actor_loss,alpha,entropy"),
        (Algorithm::D4pg, "critic_loss,actor_loss"),
    ];
    for (algorithm, extra) in columns {
        let spec = RunSpec { algorithm, ..tiny(7, ReplayKind::Prioritized) };
        let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        let first =
            csvs(&commands::train_and_store(&spec, a.path(), rlsweep::store::Existing::Replace, |_| {}).unwrap());
        let second =
            csvs(&commands::train_and_store(&spec, b.path(), rlsweep::store::Existing::Replace, |_| {}).unwrap());
        assert_eq!(first, second, "{algorithm}");
        let header = first.0.lines().next().unwrap();
        assert_eq!(header, format!("episode,steps,return,running_mean_100,{extra}"), "{algorithm}");
    }
}

/// D4PG's actors: a round of K episodes, actor 0 on the run's own
/// generators (its first, random, episode is the one-actor run's), the
/// others on theirs; the same bytes twice; n_step reaches the targets.
#[test]
fn d4pg_actors_step_in_rounds_on_their_own_generators() {
    rlsweep::runtime::init();
    let d4pg = |actors: usize, n_step: usize| RunSpec {
        algorithm: Algorithm::D4pg,
        d4pg: rlsweep::spec::D4pgSpec { actors, n_step, v_min: Some(-1500.0), v_max: Some(0.0), ..Default::default() },
        ..tiny(3, ReplayKind::Uniform)
    };
    let train = |spec: &RunSpec| rlsweep::train::train(spec, |_| {}).unwrap();
    let (one, three) = (train(&d4pg(1, 5)), train(&d4pg(3, 5)));
    assert_eq!(three, train(&d4pg(3, 5)), "the same bytes twice");
    let numbers: Vec<usize> = three.episodes.iter().map(|e| e.episode).collect();
    assert_eq!(numbers, [1, 2, 3, 4, 5, 6]);
    assert_eq!(three.tests.iter().map(|t| t.episode).collect::<Vec<_>>(), [3, 6]);
    assert_eq!(three.episodes[0].ret, one.episodes[0].ret, "actor 0 explores on the run's own streams");
    assert_ne!(three.episodes[1].ret, three.episodes[0].ret, "actor 1 has streams of its own");
    assert_ne!(three.episodes[2].ret, three.episodes[1].ret, "actor 2 has streams of its own");
    let late = |r: &rlsweep::train::RunResult| r.episodes[3..].iter().map(|e| e.ret).collect::<Vec<_>>();
    assert_ne!(late(&train(&d4pg(1, 1))), late(&one), "1- and 5-step targets learn differently");
}

#[test]
fn concurrent_runs_match_runs_alone() {
    rlsweep::runtime::init();
    let specs = [tiny(1, ReplayKind::Prioritized), tiny(2, ReplayKind::Uniform)];
    let alone_out = tempfile::tempdir().unwrap();
    let alone: Vec<(String, String)> = specs
        .iter()
        .map(|s| {
            csvs(&commands::train_and_store(s, alone_out.path(), rlsweep::store::Existing::Replace, |_| {}).unwrap())
        })
        .collect();
    let out = tempfile::tempdir().unwrap();
    let together: Vec<(String, String)> = std::thread::scope(|scope| {
        let handles: Vec<_> = specs
            .iter()
            .map(|s| {
                scope.spawn(|| {
                    csvs(&commands::train_and_store(s, out.path(), rlsweep::store::Existing::Replace, |_| {}).unwrap())
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(alone, together);
    assert_ne!(together[0], together[1], "different seeds and replays give different runs");
}

#[test]
fn run_folder_has_the_documented_files_and_columns() {
    rlsweep::runtime::init();
    let spec = tiny(4, ReplayKind::Uniform);
    let out = tempfile::tempdir().unwrap();
    let dir = commands::train_and_store(&spec, out.path(), rlsweep::store::Existing::Replace, |_| {}).unwrap();
    assert_eq!(dir, out.path().join("runs").join(spec::run_id(&spec)));
    assert!(!out.path().join("runs").join(format!("{}.partial", spec::run_id(&spec))).exists());

    let stored: RunSpec = serde_json::from_str(&std::fs::read_to_string(dir.join(store::SPEC_JSON)).unwrap()).unwrap();
    assert_eq!(stored, spec);

    let (episodes, tests) = csvs(&dir);
    let rows: Vec<Vec<&str>> = episodes.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(rows[0], ["episode", "steps", "return", "running_mean_100", "critic_loss", "actor_loss"]);
    assert_eq!(rows.len(), 1 + 6);
    let returns: Vec<f64> = rows[1..].iter().map(|r| r[2].parse().unwrap()).collect();
    for (i, r) in rows[1..].iter().enumerate() {
        assert_eq!(r[0], (i + 1).to_string());
        assert_eq!(r[1], "50", "Pendulum never terminates: every episode hits the time limit");
        let mean: f64 = r[3].parse().unwrap();
        let expected = returns[..=i].iter().sum::<f64>() / (i + 1) as f64;
        assert!((mean - expected).abs() < 1e-9, "running mean at episode {}", i + 1);
    }
    // Updates start once 60 transitions are stored: during episode 2 (steps 51–100).
    assert_eq!(rows[1][4], "", "no update in episode 1");
    assert!(rows[2][4].parse::<f64>().unwrap() > 0.0);

    let tests: Vec<Vec<f64>> =
        tests.lines().skip(1).map(|l| l.split(',').map(|c| c.parse().unwrap()).collect()).collect();
    assert_eq!(tests.len(), 2);
    for (t, episode) in tests.iter().zip([3.0, 6.0]) {
        assert_eq!(t[0], episode);
        assert!(t[3] <= t[1] && t[1] <= t[4], "min ≤ mean ≤ max");
        assert!(t[2] >= 0.0 && t[5] == 50.0);
    }

    let info = info(&dir);
    assert_eq!(info.status, Status::Completed);
    assert_eq!(info.id, spec::run_id(&spec));
    assert_eq!(info.episodes_done, 6);
    assert_eq!(info.sha256[store::EPISODES_CSV], store::sha256_hex(episodes.as_bytes()));
    assert!(info.duration_s > 0.0);
    assert!(!episodes.contains("2026-") && !info.started.is_empty(), "wall-clock only in run.json");

    // times.csv: per episode the seconds since the start, and the updates done by then (one per
    // step from the 60th transition: none in episode 1, then 41, 91, …) with the time they took.
    let times = std::fs::read_to_string(dir.join(store::TIMES_CSV)).unwrap();
    let rows: Vec<Vec<&str>> = times.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(rows[0], ["episode", "elapsed_s", "updates", "update_s"]);
    assert_eq!(rows.len(), 1 + 6);
    let mut last = (0.0, 0.0);
    for (e, r) in rows[1..].iter().enumerate() {
        let updates: u64 = r[2].parse().unwrap();
        assert_eq!(updates, (50 * (e as u64 + 1)).saturating_sub(59), "episode {}", e + 1);
        let (elapsed, in_updates): (f64, f64) = (r[1].parse().unwrap(), r[3].parse().unwrap());
        assert!(elapsed >= last.0 && in_updates >= last.1 && in_updates <= elapsed + 1e-3, "{r:?}");
        last = (elapsed, in_updates);
    }
    assert!(last.1 > 0.0, "the updates took time");
}

#[test]
fn a_diverging_run_is_recorded_as_failed_with_what_it_has() {
    rlsweep::runtime::init();
    // An absurd critic learning rate blows the critic up within a few updates.
    let spec = RunSpec { critic_lr: 1e30, actor_lr: 1e30, ..tiny(5, ReplayKind::Prioritized) };
    let out = tempfile::tempdir().unwrap();
    let err = commands::train_and_store(&spec, out.path(), rlsweep::store::Existing::Replace, |_| {}).unwrap_err();
    let rlsweep::Error::RunFailed { reason, dir, .. } = &err else { panic!("expected RunFailed, got {err}") };
    assert!(reason.contains("non-finite"), "{reason}");
    let info = info(dir);
    assert_eq!(info.status, Status::Failed);
    assert_eq!(info.reason.as_deref(), Some(reason.as_str()));
    let (episodes, _) = csvs(dir);
    assert_eq!(episodes.lines().count(), 1 + info.episodes_done);
    assert!(info.episodes_done >= 2 && info.episodes_done < 6, "stopped early, after updates began");
    assert!(!store::is_complete(out.path(), &spec::run_id(&spec)), "a failed run does not count as done");
    assert_eq!(err.exit_code(), 1);
}

/// Short runs of every algorithm on both replays and both environments,
/// trained by the binary under every path of the products this CPU has
/// (`RLSWEEP_KERNEL`): the same CSV bytes from each. Batches of 30 and 64
/// rows and widths of 48 and 64 take every strategy of the vector paths
/// (in-place and packed B, the transposed weight read both ways, masked
/// edges, one-row acting); two pixel runs add the encoder's products.
#[test]
fn every_path_of_the_products_trains_the_same_bytes() {
    use rlsweep::agents::nn::gemm::Kernel;
    let tmp = tempfile::tempdir().unwrap();
    let paths = Kernel::all_available();
    let mut compared = 0;
    let mut specs = Vec::new();
    for env in [rlsweep::envs::EnvId::PendulumV0, rlsweep::envs::EnvId::MountainCarContinuousV0] {
        for algorithm in [Algorithm::Ddpg, Algorithm::Td3, Algorithm::Sac, Algorithm::SacAutotune, Algorithm::D4pg] {
            for (replay, batch_size) in [(ReplayKind::Uniform, 30), (ReplayKind::Prioritized, 64)] {
                specs.push(RunSpec {
                    env,
                    algorithm,
                    replay,
                    episodes: 3,
                    episode_max_len: 80,
                    random_episodes: 1,
                    batch_size,
                    replay_min_size: 80,
                    hidden: vec![64, 48],
                    test: TestSpec { every_n_episode: 3, n_tests: 2 },
                    ..RunSpec::default()
                });
            }
        }
    }
    // Pixel runs (SAC-autotune, TD3, and D4PG, whose categorical critic trains the encoder): the
    // encoder's convolutions (im2col products of 7 × 7 and 3 × 3 positions per image, ∂W per
    // image, ∂x) and LayerNorm, with a 4-step action repeat so few steps cost little.
    for (env, algorithm, replay, batch_size) in [
        (rlsweep::envs::EnvId::PendulumV0, Algorithm::SacAutotune, ReplayKind::Prioritized, 30),
        (rlsweep::envs::EnvId::MountainCarContinuousV0, Algorithm::Td3, ReplayKind::Uniform, 64),
        (rlsweep::envs::EnvId::MountainCarContinuousV0, Algorithm::D4pg, ReplayKind::Prioritized, 30),
    ] {
        let pixels = rlsweep::spec::PixelSpec { size: 16, action_repeat: 4, ..Default::default() };
        specs.push(RunSpec {
            observation: rlsweep::spec::Observation::Pixels,
            pixels,
            episode_max_len: 120,
            replay_min_size: 64,
            ..RunSpec { env, algorithm, replay, batch_size, ..specs[0].clone() }
        });
    }
    for spec in &specs {
        let pixels = if spec.observation == rlsweep::spec::Observation::Pixels { "-pixels" } else { "" };
        let name = format!("{}{pixels}-{}-{}", spec.env, spec.algorithm, spec.replay);
        let file = tmp.path().join(format!("{name}.json"));
        std::fs::write(&file, serde_json::to_string(spec).unwrap()).unwrap();
        let bytes: Vec<(String, String)> = paths
            .iter()
            .map(|kernel| {
                let out = tmp.path().join(format!("{name}-{}", kernel.name()));
                let o = std::process::Command::new(env!("CARGO_BIN_EXE_rlsweep"))
                    .args(["run", file.to_str().unwrap(), "--out", out.to_str().unwrap()])
                    .env("RLSWEEP_KERNEL", kernel.name())
                    .output()
                    .unwrap();
                assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
                let dir = out.join("runs").join(spec::run_id(spec));
                assert_eq!(info(&dir).versions.kernel.as_deref(), Some(kernel.name()));
                csvs(&dir)
            })
            .collect();
        for (kernel, b) in paths.iter().zip(&bytes).skip(1) {
            assert!(b == &bytes[0], "{name}: {} differs from scalar", kernel.name());
            compared += 1;
        }
    }
    assert_eq!(compared, (2 * 5 * 2 + 3) * (paths.len() - 1), "every vector path of this CPU against the scalar one");
}

/// D4PG's diagnostics: on a support far narrower than Pendulum's returns most
/// of the target mass is clipped, episode after episode, and the run warns (in
/// run.json, and on stderr); on the support derived from the environment next
/// to nothing is, and it does not. diagnostics.csv has a clipped share per
/// training episode and the critic's Q beside the discounted returns per test phase.
#[test]
fn a_d4pg_run_on_a_narrow_support_warns_and_one_on_its_derived_support_does_not() {
    rlsweep::runtime::init();
    let d4pg = |v_min: Option<f64>, v_max: Option<f64>| RunSpec {
        algorithm: Algorithm::D4pg,
        episodes: 12,
        random_episodes: 1,
        replay_min_size: 50,
        d4pg: rlsweep::spec::D4pgSpec { v_min, v_max, ..Default::default() },
        test: TestSpec { every_n_episode: 6, n_tests: 2 },
        ..tiny(5, ReplayKind::Uniform)
    };
    let out = tempfile::tempdir().unwrap();
    let run = |spec: &RunSpec| {
        let dir = commands::train_and_store(spec, out.path(), rlsweep::store::Existing::Replace, |_| {}).unwrap();
        let csv = std::fs::read_to_string(dir.join(store::DIAGNOSTICS_CSV)).unwrap();
        let rows: Vec<(usize, String, f64)> = csv
            .lines()
            .skip(1)
            .map(|l| {
                let c: Vec<&str> = l.split(',').collect();
                (c[0].parse().unwrap(), c[1].to_owned(), c[2].parse().unwrap())
            })
            .collect();
        assert_eq!(csv.lines().next(), Some("episode,name,value"));
        (info(&dir), rows)
    };
    let shares = |rows: &[(usize, String, f64)]| -> Vec<f64> {
        rows.iter().filter(|r| r.1 == "clipped_mass").map(|r| r.2).collect()
    };

    let (narrow, rows) = run(&d4pg(Some(-2.0), Some(2.0)));
    let clipped = shares(&rows);
    assert_eq!(clipped.len(), 12, "a share for every episode with updates");
    assert!(clipped.iter().all(|&c| c > 0.5), "rewards down to −16 a step leave [−2, 2]: {clipped:?}");
    assert_eq!(narrow.warnings.len(), 1, "{:?}", narrow.warnings);
    assert!(narrow.warnings[0].contains("D4PG's support [-2, 2] clipped"), "{}", narrow.warnings[0]);

    let (fitting, rows) = run(&d4pg(None, None));
    let clipped = shares(&rows);
    assert!(clipped.iter().all(|&c| c < 0.01), "the derived support holds the returns: {clipped:?}");
    assert!(fitting.warnings.is_empty(), "{:?}", fitting.warnings);
    for name in ["test_q_start", "test_discounted_return"] {
        let phases: Vec<(usize, f64)> = rows.iter().filter(|r| r.1 == name).map(|r| (r.0, r.2)).collect();
        assert_eq!(phases.iter().map(|p| p.0).collect::<Vec<_>>(), [6, 12], "{name}");
        assert!(phases.iter().all(|p| (-1627.4..=0.0).contains(&p.1)), "{name} within the support: {phases:?}");
    }
    // Other algorithms record none.
    let sac = RunSpec { algorithm: Algorithm::Sac, ..tiny(5, ReplayKind::Uniform) };
    let dir = commands::train_and_store(&sac, out.path(), rlsweep::store::Existing::Replace, |_| {}).unwrap();
    assert!(!dir.join(store::DIAGNOSTICS_CSV).exists());
}
