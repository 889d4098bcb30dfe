//! Helpers of rlsweep's integration tests and benchmarks: sweep folders with
//! synthetic runs (no training), written through the real store, and MKL's
//! products to measure rlsweep's against ([`mkl`]).

pub mod mkl;
pub mod timing;

use rlsweep::spec::sweep::parse_sweep;
use rlsweep::store::{self, EpisodeEnd, Times};
use rlsweep::train::{EpisodeRecord, RunResult, TestRecord};
use std::path::Path;
use std::time::{Duration, SystemTime};

/// A synthetic run: its return per episode and its test-phase means (after the given episodes).
pub struct Synthetic {
    pub returns: Vec<f64>,
    pub tests: Vec<(usize, f64)>,
    pub failed: bool,
}

/// Makes `out` a sweep folder of `yaml`, with run `i` of the plan stored as `runs[i]`
/// (runs beyond `runs.len()` are left unrun). Run `i` "took" 10 + i seconds, started i seconds after the first.
pub fn synthetic_folder(out: &Path, yaml: &str, runs: &[Synthetic]) {
    let sweep = parse_sweep(yaml, Path::new("synthetic.yaml")).unwrap();
    store::prepare_sweep_dir(out, &sweep, yaml).unwrap();
    let t0 = SystemTime::UNIX_EPOCH + Duration::from_secs(1_800_000_000);
    for (i, (planned, run)) in sweep.runs.iter().zip(runs).enumerate() {
        let mut sum = 0.0;
        let episodes = run
            .returns
            .iter()
            .enumerate()
            .map(|(e, &r)| {
                sum += r;
                EpisodeRecord {
                    episode: e + 1,
                    steps: 200,
                    ret: r,
                    running_mean_100: sum / (e + 1) as f64,
                    metrics: vec![],
                }
            })
            .collect();
        let tests = run
            .tests
            .iter()
            .map(|&(episode, mean)| TestRecord {
                episode,
                mean,
                std: 1.0,
                min: mean - 1.0,
                max: mean + 1.0,
                mean_steps: 200.0,
            })
            .collect();
        let result = RunResult {
            metric_names: vec![],
            episodes,
            tests,
            failure: run.failed.then(|| "non-finite return or loss in episode 3: the run diverged".to_owned()),
            ..RunResult::default()
        };
        let started = t0 + Duration::from_secs(i as u64);
        // Episode e ends e × 0.5 s after the start.
        let episode_ends = (1..=run.returns.len())
            .map(|e| EpisodeEnd { episode: e, at: started + Duration::from_millis(500 * e as u64), updates: None })
            .collect();
        let times = Times {
            finished: started + Duration::from_secs(10 + i as u64),
            ..Times::of_one_process(started, episode_ends)
        };
        store::write_run(out, &planned.spec, &result, times, store::Existing::Replace).unwrap();
    }
}

/// `n_runs` runs of `episodes` episodes with a noisy upward learning curve, tests every 10 episodes.
pub fn learning_curves(n_runs: usize, episodes: usize, offset: f64) -> Vec<Synthetic> {
    (0..n_runs)
        .map(|r| {
            let returns: Vec<f64> = (0..episodes)
                .map(|e| {
                    let progress = e as f64 / episodes as f64;
                    -1400.0 + 1200.0 * progress + offset + 40.0 * ((r * 31 + e * 17) % 13) as f64 - 240.0
                })
                .collect();
            let tests = (10..=episodes).step_by(10).map(|e| (e, returns[e - 1] + 20.0)).collect();
            Synthetic { returns, tests, failed: false }
        })
        .collect()
}

/// A sweep of `configs` × `seeds` synthetic runs of `episodes` episodes (the
/// scale benchmark's folder): configurations are algorithm × replay × a
/// learning rate, so `configs` must be a multiple of 4. Returns the sweep
/// file and the runs in plan order (configurations outermost, as the plan
/// expands them), each configuration's curve offset by its rank.
pub fn scale_sweep(configs: usize, seeds: usize, episodes: usize) -> (String, Vec<Synthetic>) {
    assert!(configs.is_multiple_of(4) && configs > 0, "configs must be a positive multiple of 4");
    let rates: Vec<String> = (0..configs / 4).map(|i| format!("{:e}", 1e-5 * (1.0 + i as f64))).collect();
    let yaml = format!(
        "name: scale\nseeds: {seeds}\ngrid:\n  algorithm: [ddpg, sac]\n  replay: [uniform, prioritized]\n  actor_lr: [{}]\n\
         params:\n  episodes: {episodes}\n  test: {{every_n_episode: 10, n_tests: 10}}\n",
        rates.join(", ")
    );
    let runs = (0..configs).flat_map(|c| learning_curves(seeds, episodes, 3.0 * c as f64)).collect();
    (yaml, runs)
}
