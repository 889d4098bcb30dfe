//! `cargo xtask bench`: throughput benchmarks, printed as Markdown rows for
//! BENCHMARKS.md. Each figure is the best of several timed repetitions, so a
//! noisy neighbour on a shared machine shows up as less spread, not as a
//! slower number.

use rand::Rng as _;
use rlsweep::agents::{self, flops, ActionBounds, Update};
use rlsweep::envs::{self, EnvId};
use rlsweep::replay::{self, Batch, Transition};
use rlsweep::rng;
use rlsweep::spec::{Algorithm, ReplayKind, RunSpec};
use std::hint::black_box;
use std::time::{Duration, Instant};

use rlsweep_testkit as common;

/// Repetitions per measurement; the fastest one is reported.
const REPS: usize = 5;

/// Runs `work` (which does `units` units of work) REPS times; returns the best units/s.
fn best_rate(units: u64, mut work: impl FnMut()) -> f64 {
    work(); // warm-up
    let mut best = Duration::MAX;
    for _ in 0..REPS {
        let start = Instant::now();
        work();
        best = best.min(start.elapsed());
    }
    units as f64 / best.as_secs_f64()
}

/// Runs `a` and `b` (each `units` units of work) alternately `reps` times
/// each, so that a host that speeds up or slows down moves both alike; the
/// best units/s of each.
fn best_rates(units: u64, reps: usize, a: impl FnMut(), b: impl FnMut()) -> (f64, f64) {
    let (a, b) = common::timing::best_times(reps, a, b);
    (units as f64 / a, units as f64 / b)
}

/// Environment steps per second, resetting at the time limit or a terminal
/// state, with actions sweeping the whole range (clipping included).
fn env_throughput() {
    const STEPS: u64 = 1_000_000;
    println!("| env_throughput | env | steps/s |");
    println!("|---|---|---|");
    for id in [EnvId::PendulumV0, EnvId::PendulumV1, EnvId::MountainCarContinuousV0] {
        let mut env = envs::make(id, id.default_max_episode_steps());
        let mut rng = rng::seeded(0);
        let high = env.action_high()[0];
        let rate = best_rate(STEPS, || {
            env.reset(&mut rng);
            for i in 0..STEPS {
                let action = [high * 1.5 * ((i % 97) as f32 / 48.0 - 1.0)];
                let step = env.step(black_box(&action));
                if step.terminated || step.truncated {
                    env.reset(&mut rng);
                }
                black_box(step.reward);
            }
        });
        println!("| env_throughput | {id} | {rate:.3e} |");
    }
}

/// Single-core libtorch matmul throughput in FLOP/s for an (m × 256) · (256 × 256)
/// product into a preallocated output: the machine's practical FLOP bound, on
/// one thread (libtorch would use every core, and measure above one's peak).
fn matmul_flops(m: i64) -> f64 {
    const PRODUCTS: u64 = 2_000;
    tch::set_num_threads(1);
    let mut rng = rng::seeded(2);
    let mut random = |rows: i64, cols: i64| {
        let values: Vec<f32> = (0..rows * cols).map(|_| rng.random_range(-1.0..1.0)).collect();
        tch::Tensor::from_slice(&values).view([rows, cols])
    };
    let (a, b, out) = (random(m, 256), random(256, 256), tch::Tensor::zeros([m, 256], tch::kind::FLOAT_CPU));
    let rate = best_rate(PRODUCTS, || {
        for _ in 0..PRODUCTS {
            let _ = black_box(a.mm_out(&out, &b));
        }
    });
    rate * 2.0 * (m * 256 * 256) as f64
}

/// One core's fused multiply-add peak in FLOP/s: 12 independent chains of
/// 8-float FMAs (enough to cover two FMA units' latency), 2 FLOPs each, on
/// AVX2; 0 where the CPU has no FMA.
fn fma_peak_flops() -> f64 {
    #[cfg(target_arch = "x86_64")]
    {
        if !(std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")) {
            return 0.0;
        }
        const ROUNDS: u64 = 20_000_000;
        #[target_feature(enable = "avx2,fma")]
        unsafe fn chains(rounds: u64) -> f32 {
            use std::arch::x86_64::*;
            let (a, b) = (_mm256_set1_ps(0.999_999), _mm256_set1_ps(1e-7));
            let mut acc = [_mm256_set1_ps(1.0); 12];
            for _ in 0..rounds {
                for x in acc.iter_mut() {
                    *x = _mm256_fmadd_ps(*x, a, b);
                }
            }
            let mut sum = [0.0f32; 8];
            let total = acc.iter().fold(_mm256_setzero_ps(), |s, &x| _mm256_add_ps(s, x));
            _mm256_storeu_ps(sum.as_mut_ptr(), total);
            sum.iter().sum()
        }
        // SAFETY: the CPU has AVX2 and FMA (checked above).
        let rate = best_rate(ROUNDS, || {
            black_box(unsafe { chains(black_box(ROUNDS)) });
        });
        rate * 12.0 * 8.0 * 2.0
    }
    #[cfg(not(target_arch = "x86_64"))]
    0.0
}

/// An agent of `spec` with a 10,000-transition uniform buffer of
/// Pendulum-shaped transitions (obs 3, action 1) and its update's buffers.
struct Updater {
    agent: Box<dyn rlsweep::agents::Agent>,
    buffer: Box<dyn rlsweep::replay::ReplayBuffer>,
    rng: rlsweep::rng::Rng,
    batch: Batch,
    update: Update,
    batch_size: usize,
}

impl Updater {
    fn new(spec: &RunSpec) -> Self {
        let bounds = ActionBounds { low: vec![-2.0], high: vec![2.0] };
        let agent = agents::make(spec, 3, bounds, &mut rng::seeded(0));
        let mut buffer = replay::make(spec, 3, 1);
        let mut rng = rng::seeded(1);
        for _ in 0..10_000 {
            let obs: Vec<f32> = (0..3).map(|_| rng.random_range(-1.0..1.0)).collect();
            let next: Vec<f32> = (0..3).map(|_| rng.random_range(-1.0..1.0)).collect();
            let action = [rng.random_range(-2.0..2.0)];
            buffer.push(Transition {
                obs: &obs,
                action: &action,
                reward: -rng.random::<f32>(),
                next_obs: &next,
                done: false,
                discount: 0.99,
            });
        }
        Updater { agent, buffer, rng, batch: Batch::default(), update: Update::default(), batch_size: spec.batch_size }
    }

    fn updates(&mut self, n: u64) {
        for _ in 0..n {
            self.buffer.sample(self.batch_size, &mut self.rng, &mut self.batch);
            self.agent.update(&self.batch, &mut self.rng, &mut self.update);
        }
    }
}

/// Updates of each repetition.
const UPDATES: u64 = 300;

/// Gradient updates per second of `spec`'s agent on Pendulum-shaped batches
/// (best of REPS × 300).
fn update_rate(spec: &RunSpec) -> f64 {
    rlsweep::runtime::flush_denormals(); // as train does on the thread of each run
    let mut updater = Updater::new(spec);
    best_rate(UPDATES, || updater.updates(UPDATES))
}

/// Updates per second of `spec`'s agent on rlsweep's products and on MKL's,
/// two agents updated alternately (best of 2·REPS × 300 each).
fn update_rates(spec: &RunSpec) -> (f64, f64) {
    rlsweep::runtime::flush_denormals();
    let (mut ours, mut mkl) = (Updater::new(spec), Updater::new(spec));
    best_rates(
        UPDATES,
        2 * REPS,
        || ours.updates(UPDATES),
        || {
            common::mkl::use_mkl(true);
            mkl.updates(UPDATES);
            common::mkl::use_mkl(false);
        },
    )
}

const ALGORITHMS: [Algorithm; 5] =
    [Algorithm::Ddpg, Algorithm::Td3, Algorithm::Sac, Algorithm::SacAutotune, Algorithm::D4pg];

/// Gradient updates per second, hidden 256×256, for each algorithm and batch
/// size, on rlsweep's products and on MKL's side by side (the same update code,
/// only the products differ; rlsweep's also fuse bias, ReLU and its mask),
/// with the matmul FLOPs of an update and the fraction of MKL's matmul
/// throughput (measured here, at the same batch size) that the update reaches.
fn update_throughput() {
    let peak_256 = matmul_flops(256);
    let peak_30 = matmul_flops(30);
    println!("| matmul_throughput | shape | GFLOP/s |");
    println!("|---|---|---|");
    println!("| matmul_throughput | one core's 256-bit FMA peak | {:.1} |", fma_peak_flops() / 1e9);
    println!("| matmul_throughput | 256×256 · 256×256 | {:.1} |", peak_256 / 1e9);
    println!("| matmul_throughput | 30×256 · 256×256 | {:.1} |", peak_30 / 1e9);
    println!();
    println!(
        "| update_throughput | algorithm | batch | updates/s | MKL updates/s | ÷ MKL | MFLOP/update | GFLOP/s | of matmul | bound updates/s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for algorithm in ALGORITHMS {
        for batch_size in [30, 256] {
            let spec = RunSpec { algorithm, batch_size, ..RunSpec::default() };
            let (rate, mkl) = update_rates(&spec);
            let flops = 2.0 * batch_size as f64 * flops::update_macs(&spec, 3, 1);
            let peak = if batch_size == 256 { peak_256 } else { peak_30 };
            println!(
                "| update_throughput | {algorithm} | {batch_size} | {rate:.0} | {mkl:.0} | {:.2}× | {:.1} | {:.1} | {:.1}% | {:.0} |",
                rate / mkl,
                flops / 1e6,
                rate * flops / 1e9,
                100.0 * rate * flops / peak,
                peak / flops
            );
        }
    }
}

/// µs per call of one product shape in a hot loop: rlsweep's and MKL's, alternately.
fn product_times(transpose: (bool, bool), (m, n, k): (usize, usize, usize), epilogue: &str) -> (f64, f64) {
    use rlsweep::agents::nn::gemm::{gemm, Epilogue};
    const CALLS: u64 = 200;
    let mut rng = rng::seeded(4);
    let mut random = |len: usize| -> Vec<f32> { (0..len).map(|_| rng.random_range(-1.0..1.0)).collect() };
    let (a, b, mut c, bias, mask) = (random(m * k), random(k * n), random(m * n), random(n), random(m * n));
    let epilogue = match epilogue {
        "bias+relu" => Epilogue::BiasRelu(&bias),
        "mask" => Epilogue::ReluMask(&mask),
        _ => Epilogue::Store,
    };
    let c = std::cell::RefCell::new(&mut c);
    let calls = |mkl: bool| {
        common::mkl::use_mkl(mkl);
        let mut c = c.borrow_mut();
        for _ in 0..CALLS {
            gemm(transpose.0, transpose.1, (m, n, k), &a, &b, epilogue, &mut c[..]);
            black_box(&c);
        }
        common::mkl::use_mkl(false);
    };
    let (ours, mkl) = best_rates(CALLS, 30, || calls(false), || calls(true));
    (1e6 / ours, 1e6 / mkl)
}

/// A product as `products` measures it: its name, (transpose A, transpose B), (m, n, k), its epilogue.
type ProductShape = (&'static str, (bool, bool), (usize, usize, usize), &'static str);

/// The matrix products of an update (hidden 256, observation 3, action 1),
/// each alone in a hot loop, as the networks call them — rlsweep's (with the
/// epilogue the network fuses into it) beside MKL's (the product alone, then
/// the same epilogue as a pass): what the products cost in cache.
fn products() {
    println!("| products | product | shape | µs/call | MKL µs/call | ÷ MKL | GFLOP/s |");
    println!("|---|---|---|---|---|---|---|");
    for rows in [1, 30, 256] {
        let shapes: [ProductShape; 9] = [
            ("hidden forward (x W + b, ReLU)", (false, false), (rows, 256, 256), "bias+relu"),
            ("hidden input gradient ((g Wᵀ) ⊙ 1[h > 0])", (false, true), (rows, 256, 256), "mask"),
            ("hidden weight gradient (hᵀ g)", (true, false), (256, 256, rows), "store"),
            ("first layer forward, 4 → 256", (false, false), (rows, 256, 4), "bias+relu"),
            ("first layer weight gradient", (true, false), (4, 256, rows), "store"),
            ("first layer input gradient (critic's action)", (false, true), (rows, 4, 256), "store"),
            ("last layer forward, 256 → 1", (false, false), (rows, 1, 256), "bias"),
            ("last layer weight gradient", (true, false), (256, 1, rows), "store"),
            ("last layer input gradient", (false, true), (rows, 256, 1), "mask"),
        ];
        for (name, transpose, (m, n, k), epilogue) in shapes {
            if rows == 1 && !name.contains("forward") {
                continue; // acting: forward passes of one row only
            }
            let (ours, mkl) = product_times(transpose, (m, n, k), epilogue);
            println!(
                "| products | {name} | {m} × {k} · {k} × {n} | {ours:.2} | {mkl:.2} | {:.2}× | {:.0} |",
                mkl / ours,
                2.0 * (m * n * k) as f64 / ours / 1e3
            );
        }
    }
}

/// Whole training (env, acting, replay, updates, one short test phase): env
/// steps per second, and the share of the time that is not the updates
/// themselves (the update rate measured here, for the same configuration).
fn training_throughput() {
    println!(
        "| training_throughput | algorithm | replay | env steps/s | updates | update-only updates/s | not update |"
    );
    println!("|---|---|---|---|---|---|---|");
    for algorithm in ALGORITHMS {
        for replay in [ReplayKind::Uniform, ReplayKind::Prioritized] {
            let spec = RunSpec {
                algorithm,
                replay,
                episodes: 8,
                random_episodes: 1,
                replay_min_size: 200,
                // One test phase at the very end, of one episode: nearly all time is training.
                test: rlsweep::spec::TestSpec { every_n_episode: 8, n_tests: 1 },
                ..RunSpec::default()
            };
            let steps = (spec.episodes * spec.episode_max_len) as u64;
            // An update on every step from the one that fills the buffer to replay_min_size.
            let updates = (steps as usize - spec.replay_min_size + 1) * spec.n_updates_per_step;
            let rate = best_rate(steps, || {
                black_box(rlsweep::train::train(&spec, |_| {}).unwrap());
            });
            let update_rate = update_rate(&spec);
            let not_update = 1.0 - (updates as f64 / update_rate) / (steps as f64 / rate);
            println!(
                "| training_throughput | {algorithm} | {replay} | {rate:.0} | {updates} | {update_rate:.0} | {:.1}% |",
                100.0 * not_update
            );
        }
    }
}

/// `sweeps/NAME.yaml`, parsed, and its text.
fn shipped_sweep(name: &str) -> (rlsweep::spec::sweep::Sweep, String) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("sweeps/{name}.yaml"));
    let source = std::fs::read_to_string(&path).unwrap();
    (rlsweep::spec::sweep::parse_sweep(&source, &path).unwrap(), source)
}

/// Runs of `sweeps/pendulum.yaml` (seed 0, uniform replay; TD3 and D4PG on
/// DDPG's settings, D4PG with its defaults), each alone on its thread — full length at its batch of 30, and
/// the first 30 episodes at batch 256 — : the update rate inside the run (its
/// updates over the time spent sampling and updating, as the run measures it
/// for times.csv) against `update_rate` of the same spec just before and after.
fn run_throughput() {
    let (sweep, _) = shipped_sweep("pendulum");
    println!(
        "| run_throughput | algorithm | batch | episodes | run s | updates | in-run updates/s | update bench before / after | in-run ÷ bench | in updates |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for (algorithm, batch_size) in ALGORITHMS.into_iter().flat_map(|a| [(a, 30), (a, 256)]) {
        let like = if matches!(algorithm, Algorithm::Td3 | Algorithm::D4pg) { Algorithm::Ddpg } else { algorithm };
        let planned = sweep
            .runs
            .iter()
            .find(|r| r.spec.algorithm == like && r.spec.replay == ReplayKind::Uniform && r.seed == 0)
            .expect("pendulum.yaml has every algorithm with uniform replay");
        let episodes = if batch_size == 30 { planned.spec.episodes } else { 30 };
        let spec = RunSpec { algorithm, batch_size, episodes, ..planned.spec.clone() };
        let before = update_rate(&spec);
        let mut clock = rlsweep::train::UpdateClock::default();
        let start = Instant::now();
        black_box(rlsweep::train::train(&spec, |p| clock = p.updates.unwrap_or_default()).unwrap());
        let seconds = start.elapsed().as_secs_f64();
        let after = update_rate(&spec);
        let bench = (before + after) / 2.0;
        println!(
            "| run_throughput | {algorithm} | {batch_size} | {episodes} | {seconds:.1} | {} | {:.0} | {before:.0} / {after:.0} | {:.1}% | {:.1}% |",
            clock.updates,
            clock.rate(),
            100.0 * clock.rate() / bench,
            100.0 * clock.seconds / seconds
        );
    }
}

/// Parallel efficiency of the smoke sweep: (sum of run durations / jobs) / wall time.
fn sweep_efficiency() {
    let (sweep, source) = shipped_sweep("smoke");
    println!("| sweep_efficiency | sweep | jobs | runs | wall s | sum of run s | efficiency |");
    println!("|---|---|---|---|---|---|---|");
    for jobs in [1, 2] {
        let out = std::env::temp_dir().join(format!("rlsweep-bench-sweep-{}-{jobs}", std::process::id()));
        let options = rlsweep::exec::Options { jobs, force: true, rerun_stale: false };
        let s = rlsweep::exec::run_sweep(&sweep, &source, &out, &options).unwrap();
        let _ = std::fs::remove_dir_all(&out);
        let efficiency = s.run_seconds / jobs as f64 / s.wall_seconds;
        println!(
            "| sweep_efficiency | smoke | {jobs} | {} | {:.2} | {:.2} | {:.1}% |",
            s.completed,
            s.wall_seconds,
            s.run_seconds,
            100.0 * efficiency
        );
    }
}

/// `rlsweep report` on 120 synthetic runs × 300 episodes (6 configurations × 20 seeds).
fn report_time() {
    const SWEEP: &str = "name: bench\nseeds: 20\ngrid:\n  algorithm: [ddpg, sac, sac_autotune]\n  replay: [uniform, prioritized]\nparams:\n  episodes: 300\n";
    let dir = std::env::temp_dir().join(format!("rlsweep-bench-report-{}", std::process::id()));
    let runs: Vec<common::Synthetic> = (0..6).flat_map(|c| common::learning_curves(20, 300, 50.0 * c as f64)).collect();
    common::synthetic_folder(&dir, SWEEP, &runs);
    let mut best = Duration::MAX;
    for _ in 0..3 {
        let start = Instant::now();
        black_box(rlsweep::report::report(&dir).unwrap());
        best = best.min(start.elapsed());
    }
    let _ = std::fs::remove_dir_all(&dir);
    println!("| report_time | runs | episodes | seconds |");
    println!("|---|---|---|---|");
    println!("| report_time | 120 | 300 | {:.2} |", best.as_secs_f64());
}

/// Writing one checkpoint of a full-length MountainCar run (the study's table:
/// DDPG, 256 × 256, prioritized replay) at the end: the agent, 300,000
/// transitions with their priorities, encoded, hashed, written and synced.
fn checkpoint_write() {
    use rlsweep::checkpoint::{self, Header, StateWriter};
    let spec = RunSpec {
        env: EnvId::MountainCarContinuousV0,
        replay: ReplayKind::Prioritized,
        batch_size: 100,
        episode_max_len: 1000,
        ..RunSpec::default()
    };
    let bounds = ActionBounds { low: vec![-1.0], high: vec![1.0] };
    let agent = agents::make(&spec, 2, bounds, &mut rng::seeded(0));
    let mut buffer = replay::make(&spec, 2, 1);
    let mut r = rng::seeded(1);
    for _ in 0..300_000 {
        let (obs, next): ([f32; 2], [f32; 2]) = ([r.random(), r.random()], [r.random(), r.random()]);
        let t = Transition {
            obs: &obs,
            action: &[r.random()],
            reward: r.random(),
            next_obs: &next,
            done: false,
            discount: 0.99,
        };
        buffer.push(t);
    }
    let indices: Vec<usize> = (0..300_000).step_by(7).collect();
    let deltas: Vec<f32> = indices.iter().map(|_| r.random()).collect();
    buffer.update_priorities(&indices, &deltas);
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = 0;
    let rate = best_rate(1, || {
        let mut w = StateWriter::default();
        agent.save(&mut w);
        buffer.save(&mut w);
        let header = Header { run_id: "0".repeat(64), trajectory: rlsweep::spec::TRAJECTORY_VERSION, episode: 300 };
        let encoded = checkpoint::encode(&header, w);
        bytes = encoded.len();
        checkpoint::write(dir.path(), &encoded).unwrap();
    });
    println!("| checkpoint_write | transitions | MB | ms per checkpoint |");
    println!("|---|---|---|---|");
    println!("| checkpoint_write | 300000 | {:.1} | {:.1} |", bytes as f64 / 1e6, 1e3 / rate);
}

fn main() {
    rlsweep::runtime::init();
    let only = std::env::args().skip(1).find(|a| !a.starts_with('-'));
    let benches: [(&str, fn()); 8] = [
        ("env_throughput", env_throughput),
        ("update_throughput", update_throughput),
        ("products", products),
        ("training_throughput", training_throughput),
        ("run_throughput", run_throughput),
        ("sweep_efficiency", sweep_efficiency),
        ("report_time", report_time),
        ("checkpoint_write", checkpoint_write),
    ];
    for (name, bench) in benches {
        if only.as_deref().is_none_or(|o| name.contains(o)) {
            bench();
        }
    }
}
