//! `cargo xtask bench`: throughput benchmarks, printed as Markdown rows for
//! BENCHMARKS.md. Each figure is the best of several timed repetitions, so a
//! noisy neighbour on a shared machine shows up as less spread, not as a
//! slower number.

use rlsweep::envs::{self, EnvId};
use rlsweep::rng;
use std::hint::black_box;
use std::time::{Duration, Instant};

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

/// Environment steps per second, resetting at the time limit or a terminal
/// state, with actions sweeping the whole range (clipping included).
fn env_throughput() {
    const STEPS: u64 = 1_000_000;
    println!("| env_throughput | env | steps/s |");
    println!("|---|---|---|");
    for id in [
        EnvId::PendulumV0,
        EnvId::PendulumV1,
        EnvId::MountainCarContinuousV0,
    ] {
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

fn main() {
    rlsweep::runtime::init();
    env_throughput();
}
