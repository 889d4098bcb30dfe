//! The benches' timing: the best of several repetitions, two pieces of work
//! alternated so that a host that speeds up or slows down moves both alike.

use std::time::{Duration, Instant};

/// Runs `a` and `b` once each to warm up, then alternately `reps` times each;
/// the best seconds of each.
pub fn best_times(reps: usize, mut a: impl FnMut(), mut b: impl FnMut()) -> (f64, f64) {
    a();
    b();
    let (mut best_a, mut best_b) = (Duration::MAX, Duration::MAX);
    for _ in 0..reps {
        let start = Instant::now();
        a();
        best_a = best_a.min(start.elapsed());
        let start = Instant::now();
        b();
        best_b = best_b.min(start.elapsed());
    }
    (best_a.as_secs_f64(), best_b.as_secs_f64())
}
