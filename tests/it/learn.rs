//! Learning checks: long runs that show an algorithm really learns. Not in the
//! default suite (`#[ignore]`); run with `cargo xtask learn NAME`, e.g.
//! `cargo xtask learn ddpg-pendulum`.

use rlsweep::spec::{Algorithm, RunSpec, TestSpec};
use rlsweep::train;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// Trains `base` for each seed (as many in parallel as there are cores),
/// prints every seed's test-phase means, and asserts that the mean over seeds
/// of the last test phase is above `threshold`.
fn learning_check(name: &str, base: RunSpec, seeds: &[u64], threshold: f64) {
    let results = train_seeds(name, &base, seeds);
    let last: Vec<f64> = results.iter().map(|(_, r)| r.tests.last().unwrap().mean).collect();
    let mean = last.iter().sum::<f64>() / last.len() as f64;
    let sd = (last.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (last.len() - 1) as f64).sqrt();
    println!("{name}: last test phase, mean over {} seeds: {mean:.1} ± {sd:.1} (pass: > {threshold})", last.len());
    assert!(mean > threshold, "{name}: mean of the last test phase {mean:.1} is not above {threshold}");
}

/// Trains `base` for each seed (as many in parallel as there are cores) and
/// prints every seed's test-phase means; returns the runs by seed.
fn train_seeds(name: &str, base: &RunSpec, seeds: &[u64]) -> Vec<(u64, train::RunResult)> {
    rlsweep::runtime::init();
    let next = AtomicUsize::new(0);
    let results = Mutex::new(Vec::new());
    let workers = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1).min(seeds.len());
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                let Some(&seed) = seeds.get(i) else { break };
                let spec = RunSpec { seed, ..base.clone() };
                let result = train::train(&spec, |_| {}).unwrap();
                assert!(result.failure.is_none(), "seed {seed} failed: {:?}", result.failure);
                results.lock().unwrap().push((seed, result));
            });
        }
    });
    let mut results = results.into_inner().unwrap();
    results.sort_by_key(|(seed, _)| *seed);

    println!("{name}: test-phase mean return per seed ({} test episodes each)", base.test.n_tests);
    let episodes: Vec<String> = results[0].1.tests.iter().map(|t| format!("{:>8}", t.episode)).collect();
    println!("seed | {}", episodes.join(" "));
    for (seed, result) in &results {
        let means: Vec<String> = result.tests.iter().map(|t| format!("{:>8.1}", t.mean)).collect();
        println!("{seed:>4} | {}", means.join(" "));
    }
    results
}

/// DDPG on Pendulum-v0 with the study's defaults, 150 episodes, 5 seeds:
/// better than −500 (a random policy scores about −1200).
#[test]
#[ignore = "long learning check: cargo xtask learn ddpg-pendulum"]
fn ddpg_pendulum() {
    let base = RunSpec { episodes: 150, test: TestSpec { every_n_episode: 10, n_tests: 100 }, ..RunSpec::default() };
    learning_check("ddpg-pendulum", base, &[0, 1, 2, 3, 4], -500.0);
}

/// The study's Pendulum-v0 table with SAC α 0.2, 100 episodes, except the
/// learning rate: 3·10⁻⁴ for actor and critic, the value of the SAC and TD3
/// papers. With the study's 10⁻⁴ neither algorithm gets there in 100
/// episodes (SAC −495 ± 206, TD3 −1195 ± 32 over these 5 seeds; BENCHMARKS.md
/// has the numbers), though every loss is checked against a hand computation
/// in the unit tests.
fn study_pendulum(algorithm: Algorithm) -> RunSpec {
    RunSpec { algorithm, alpha: 0.2, episodes: 100, actor_lr: 3e-4, critic_lr: 3e-4, ..RunSpec::default() }
}

/// SAC with fixed α = 0.2 on Pendulum-v0: better than −300 after 100 episodes.
#[test]
#[ignore = "long learning check: cargo xtask learn sac-pendulum"]
fn sac_pendulum() {
    learning_check("sac-pendulum", study_pendulum(Algorithm::Sac), &[0, 1, 2, 3, 4], -300.0);
}

/// SAC with entropy autotune on Pendulum-v0: better than −300 after 100 episodes.
#[test]
#[ignore = "long learning check: cargo xtask learn sac-autotune-pendulum"]
fn sac_autotune_pendulum() {
    learning_check("sac-autotune-pendulum", study_pendulum(Algorithm::SacAutotune), &[0, 1, 2, 3, 4], -300.0);
}

/// TD3 on Pendulum-v0: better than −300 after 100 episodes. TD3 also takes its
/// paper's τ = 0.005: with the study's τ = 0.001 its delayed target updates
/// (every second step) leave the targets too slow to learn in 100 episodes.
#[test]
#[ignore = "long learning check: cargo xtask learn td3-pendulum"]
fn td3_pendulum() {
    let spec = RunSpec { soft_target_tau: 0.005, ..study_pendulum(Algorithm::Td3) };
    learning_check("td3-pendulum", spec, &[0, 1, 2, 3, 4], -300.0);
}

/// D4PG on Pendulum-v0: better than −300 after 100 episodes, with its
/// defaults (51 atoms, 5-step returns, one actor) on a support that spans
/// Pendulum's returns ([−1500, 0]) and TD3's τ = 0.005 and lr 3·10⁻⁴.
#[test]
#[ignore = "long learning check: cargo xtask learn d4pg-pendulum"]
fn d4pg_pendulum() {
    let d4pg = rlsweep::spec::D4pgSpec { v_min: Some(-1500.0), v_max: Some(0.0), ..Default::default() };
    let spec = RunSpec { soft_target_tau: 0.005, d4pg, ..study_pendulum(Algorithm::D4pg) };
    learning_check("d4pg-pendulum", spec, &[0, 1, 2, 3, 4], -300.0);
}

/// SAC-autotune from pixels on Pendulum-v0: sweeps/pixels-pendulum.yaml's
/// DrQ configuration (64 × 64 pictures, 3 stacked frames, action repeat 2,
/// the random shift), 5 seeds of 100 episodes: the IQM over the seeds of the
/// final return (the mean of the last 3 test phases) is at least −170 (the
/// same agent on the state: about −146; random: about −1,200). Each seed is
/// tens of minutes on one core.
#[test]
#[ignore = "long learning check: cargo xtask learn pixels-pendulum"]
fn pixels_pendulum() {
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/pixels-pendulum.yaml");
    let sweep = rlsweep::spec::sweep::load_sweep(&file).unwrap();
    let config = "observation=pixels pixels.shift=4";
    let base = sweep.runs.iter().find(|r| r.config == config).expect("the DrQ configuration").spec.clone();
    let results = train_seeds("pixels-pendulum", &base, &[0, 1, 2, 3, 4]);
    let finals: Vec<f64> =
        results.iter().map(|(_, r)| r.tests.iter().rev().take(3).map(|t| t.mean).sum::<f64>() / 3.0).collect();
    let iqm = rlsweep::stats::robust::iqm(&finals);
    println!("pixels-pendulum: final returns {finals:.1?}, IQM {iqm:.1} (pass: ≥ −170)");
    assert!(iqm >= -170.0, "pixels-pendulum: the IQM of the final returns {iqm:.1} is below −170");
}
