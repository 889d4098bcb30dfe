//! Replay buffers: capacity and wrap-around, priority-proportional sampling
//! (chi-square), importance weights against a brute-force computation, β schedule.

use rlsweep::replay::{Batch, PrioritizedReplay, ReplayBuffer, Transition, UniformReplay};
use rlsweep::rng;
use rlsweep::spec::PrioritizedSpec;

/// Pushes transition number `k`: every field encodes k, so a sample tells which one it is.
fn push(buffer: &mut dyn ReplayBuffer, k: usize) {
    let x = k as f32;
    buffer.push(Transition {
        obs: &[x, x + 0.5],
        action: &[-x],
        reward: x,
        next_obs: &[x + 1.0, x + 1.5],
        done: k % 2 == 0,
        discount: 1.0 / (x + 2.0),
    });
}

#[test]
fn capacity_is_never_exceeded_and_the_oldest_are_overwritten() {
    let spec = PrioritizedSpec::default();
    let buffers: Vec<Box<dyn ReplayBuffer>> =
        vec![Box::new(UniformReplay::new(7, 2, 1)), Box::new(PrioritizedReplay::new(7, 2, 1, &spec))];
    for mut buffer in buffers {
        for k in 0..25 {
            push(buffer.as_mut(), k);
            assert_eq!(buffer.len(), (k + 1).min(7));
            assert_eq!(buffer.capacity(), 7);
        }
        let mut batch = Batch::default();
        buffer.sample(500, &mut rng::seeded(0), &mut batch);
        assert_eq!(batch.len(), 500);
        assert_eq!(batch.obs.len(), 1000);
        for (j, &r) in batch.rewards.iter().enumerate() {
            let k = r as usize;
            assert!((18..25).contains(&k), "transition {k} should have been overwritten");
            // Fields of one sample belong to the same transition.
            assert_eq!(batch.obs[2 * j..2 * j + 2], [r, r + 0.5]);
            assert_eq!(batch.actions[j], -r);
            assert_eq!(batch.next_obs[2 * j..2 * j + 2], [r + 1.0, r + 1.5]);
            assert_eq!(batch.dones[j], if k % 2 == 0 { 1.0 } else { 0.0 });
        }
    }
}

#[test]
fn uniform_sampling_has_unit_weights_and_covers_the_buffer() {
    let mut buffer = UniformReplay::new(100, 2, 1);
    for k in 0..10 {
        push(&mut buffer, k);
    }
    let mut batch = Batch::default();
    let mut counts = [0usize; 10];
    let mut rng = rng::seeded(4);
    for _ in 0..200 {
        buffer.sample(50, &mut rng, &mut batch);
        assert!(batch.weights.iter().all(|&w| w == 1.0));
        for &r in &batch.rewards {
            counts[r as usize] += 1;
        }
    }
    // 10 000 draws, expected 1000 each: chi-square with 9 dof, far below the 1e-6 tail (≈ 46).
    let chi2: f64 = counts.iter().map(|&c| (c as f64 - 1000.0).powi(2) / 1000.0).sum();
    assert!(chi2 < 46.0, "chi-square {chi2}, counts {counts:?}");
}

/// A prioritized buffer of 8 transitions whose priorities are set from TD errors.
fn prioritized_with(td_errors: &[f32], spec: &PrioritizedSpec) -> PrioritizedReplay {
    let mut buffer = PrioritizedReplay::new(8, 2, 1, spec);
    for k in 0..td_errors.len() {
        push(&mut buffer, k);
    }
    let indices: Vec<usize> = (0..td_errors.len()).collect();
    buffer.update_priorities(&indices, td_errors);
    buffer
}

#[test]
fn priorities_are_td_error_plus_eps_to_the_alpha() {
    let spec = PrioritizedSpec { alpha: 0.6, eps: 1e-5, ..Default::default() };
    let td = [0.5f32, -2.0, 0.0, 3.0];
    let buffer = prioritized_with(&td, &spec);
    for (i, &d) in td.iter().enumerate() {
        let expected = (f64::from(d).abs() + 1e-5).powf(0.6);
        assert!((buffer.priority(i) - expected).abs() < 1e-12, "slot {i}");
    }
}

#[test]
fn new_transitions_get_the_largest_priority_so_far() {
    let spec = PrioritizedSpec::default();
    let mut buffer = prioritized_with(&[0.1, 5.0, 0.2], &spec);
    let max = (5.0f64 + spec.eps).powf(spec.alpha);
    push(&mut buffer, 3);
    assert!((buffer.priority(3) - max).abs() < 1e-12);
    // Before any update the maximum is 1.
    let mut fresh = PrioritizedReplay::new(4, 2, 1, &spec);
    push(&mut fresh, 0);
    assert_eq!(fresh.priority(0), 1.0);
}

#[test]
fn sampling_frequencies_are_proportional_to_priorities() {
    let spec = PrioritizedSpec { alpha: 0.6, ..Default::default() };
    let td = [0.1f32, 0.5, 1.0, 2.0, 4.0, 0.0, 3.0, 8.0];
    let mut buffer = prioritized_with(&td, &spec);
    let p: Vec<f64> = (0..8).map(|i| buffer.priority(i)).collect();
    let total: f64 = p.iter().sum();

    let mut counts = [0usize; 8];
    let mut batch = Batch::default();
    let mut rng = rng::seeded(9);
    let rounds = 2000;
    for _ in 0..rounds {
        buffer.sample(32, &mut rng, &mut batch);
        for &i in &batch.indices {
            counts[i] += 1;
        }
    }
    let n = (rounds * 32) as f64;
    // Stratified sampling has less variance than i.i.d. draws, so the i.i.d.
    // chi-square bound (7 dof, 1e-6 tail ≈ 38) is conservative.
    let chi2: f64 = counts.iter().zip(&p).map(|(&c, &pi)| (c as f64 - n * pi / total).powi(2) / (n * pi / total)).sum();
    assert!(
        chi2 < 38.0,
        "chi-square {chi2}, counts {counts:?}, expected {:?}",
        p.iter().map(|pi| n * pi / total).collect::<Vec<_>>()
    );
}

#[test]
fn importance_weights_match_a_brute_force_computation() {
    let spec = PrioritizedSpec { alpha: 0.7, beta_start: 0.4, beta_frames: 20.0, eps: 1e-3 };
    let td = [0.3f32, 1.5, 0.05, 2.5, 0.7];
    let mut buffer = prioritized_with(&td, &spec);
    let mut batch = Batch::default();
    let mut rng = rng::seeded(2);
    for round in 0..30 {
        // β grows with every push (= env step): 5 pushes so far, one more per round.
        let beta = (0.4 + 0.6 * ((5 + round) as f64 / 20.0)).min(1.0);
        assert!((buffer.beta() - beta).abs() < 1e-12, "β at frame {}", 5 + round);
        buffer.sample(16, &mut rng, &mut batch);
        let n = buffer.len();
        let p: Vec<f64> = (0..n).map(|i| buffer.priority(i)).collect();
        let total: f64 = p.iter().sum();
        let weight = |pi: f64| (n as f64 * pi / total).powf(-beta);
        let max_w = p.iter().map(|&pi| weight(pi)).fold(0.0, f64::max);
        for (&i, &w) in batch.indices.iter().zip(&batch.weights) {
            let expected = weight(p[i]) / max_w;
            assert!((f64::from(w) - expected).abs() < 1e-6, "slot {i}: {w} vs {expected}");
            assert!(w <= 1.0 + 1e-6);
        }
        let indices = batch.indices.clone();
        let errors: Vec<f32> = indices.iter().map(|&i| ((i * 7 + round) % 5) as f32 * 0.4).collect();
        buffer.update_priorities(&indices, &errors);
        push(&mut buffer, 5 + round);
    }
    assert_eq!(buffer.beta(), 1.0, "β reaches 1 after beta_frames steps and stays");
}

#[test]
fn d4pg_buffers_keep_each_transitions_discount_through_wrap_around_and_checkpoints() {
    use rlsweep::checkpoint::{self, StateWriter};
    use rlsweep::replay;
    use rlsweep::spec::{Algorithm, ReplayKind, RunSpec};
    for kind in [ReplayKind::Uniform, ReplayKind::Prioritized] {
        let d4pg = RunSpec {
            algorithm: Algorithm::D4pg,
            replay: kind,
            batch_size: 5,
            replay_min_size: 5,
            replay_max_size: 7,
            ..RunSpec::default()
        };
        let mut buffer = replay::make(&d4pg, 2, 1);
        (0..12).for_each(|k| push(buffer.as_mut(), k));
        let mut batch = Batch::default();
        buffer.sample(64, &mut rng::seeded(3), &mut batch);
        // Transition k has reward k and discount 1/(k + 2); only 5 … 11 are left.
        for (r, g) in batch.rewards.iter().zip(&batch.discounts) {
            assert!((5.0..12.0).contains(r), "{kind:?}: transition {r} was overwritten");
            assert_eq!(*g, 1.0 / (r + 2.0), "{kind:?}: the discount stored with transition {r}");
        }
        assert_eq!(batch.discounts.len(), 64);
        let mut saved = StateWriter::default();
        buffer.save(&mut saved);
        let mut restored = replay::make(&d4pg, 2, 1);
        let bytes = checkpoint::encode(&checkpoint::Header { run_id: "x".into(), trajectory: 0, episode: 0 }, saved);
        let (_, state) = checkpoint::decode(&bytes).unwrap();
        let mut r = checkpoint::reader(state);
        restored.restore(&mut r).unwrap();
        r.finish().unwrap();
        let mut again = Batch::default();
        restored.sample(64, &mut rng::seeded(3), &mut again);
        assert_eq!((&again.rewards, &again.discounts), (&batch.rewards, &batch.discounts), "{kind:?}");

        // Other algorithms' buffers keep none: their targets use γ.
        let mut one_step = replay::make(&RunSpec { algorithm: Algorithm::Ddpg, ..d4pg.clone() }, 2, 1);
        (0..3).for_each(|k| push(one_step.as_mut(), k));
        one_step.sample(4, &mut rng::seeded(3), &mut batch);
        assert!(batch.discounts.is_empty());
    }
}
