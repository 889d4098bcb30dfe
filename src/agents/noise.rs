//! Exploration: Ornstein–Uhlenbeck and Gaussian noise, and the study's ε schedule.
//!
//! All draws come from the generator passed in (the run's own).

use super::ActionBounds;
use crate::checkpoint::{Corrupt, Persist, StateReader, StateWriter};
use crate::math;
use crate::rng::Rng;
use crate::spec::{EpsilonSpec, OuSpec};

/// Temporally correlated noise, one process per action dimension:
/// x ← x + θ(μ − x) + σ·N(0, 1) (Euler step with dt = 1), x = μ after a reset.
#[derive(Debug, Clone)]
pub struct OrnsteinUhlenbeck {
    mu: f64,
    sigma: f64,
    theta: f64,
    state: Vec<f64>,
}

impl OrnsteinUhlenbeck {
    /// A process of `dim` components, starting at μ.
    pub fn new(spec: &OuSpec, dim: usize) -> Self {
        OrnsteinUhlenbeck { mu: spec.mu, sigma: spec.sigma, theta: spec.theta, state: vec![spec.mu; dim] }
    }

    /// Back to x = μ (at the start of every episode).
    pub fn reset(&mut self) {
        self.state.fill(self.mu);
    }

    /// Advances one step and returns the new x.
    pub fn sample(&mut self, rng: &mut Rng) -> &[f64] {
        for x in &mut self.state {
            let n = math::standard_normal(rng);
            *x += self.theta * (self.mu - *x) + self.sigma * n;
        }
        &self.state
    }
}

impl Persist for OrnsteinUhlenbeck {
    fn save(&self, w: &mut StateWriter) {
        w.section("ou");
        w.f64s(&self.state);
    }

    fn restore(&mut self, r: &mut StateReader<'_>) -> Result<(), Corrupt> {
        r.section("ou")?;
        let state = r.f64s()?;
        if state.len() != self.state.len() {
            return Err(Corrupt(format!("OU noise of {} components, expected {}", state.len(), self.state.len())));
        }
        self.state = state;
        Ok(())
    }
}

/// Independent noise σ·N(0, 1) per component.
#[derive(Debug, Clone)]
pub struct Gaussian {
    sigma: f64,
}

impl Gaussian {
    /// Noise of standard deviation `sigma`.
    pub fn new(sigma: f64) -> Self {
        Gaussian { sigma }
    }

    /// Fills `out` with fresh draws.
    pub fn sample(&self, rng: &mut Rng, out: &mut [f64]) {
        for x in out {
            let n = math::standard_normal(rng);
            *x = self.sigma * n;
        }
    }

    /// TD3's and D4PG's exploratory action μ(s) + σ·N(0, 1)·(high − low)/2
    /// per component (σ in units of the action scale), clipped to the bounds
    /// when `clip` ([`explore`]).
    pub fn explore(&self, mean: &[f32], bounds: &ActionBounds, clip: bool, rng: &mut Rng) -> Vec<f32> {
        let mut noise = vec![0.0; mean.len()];
        self.sample(rng, &mut noise);
        let scale = bounds.low.iter().zip(&bounds.high).map(|(l, h)| f64::from(h - l) / 2.0);
        let noise: Vec<f64> = noise.iter().zip(scale).map(|(n, s)| n * s).collect();
        explore(mean, 1.0, &noise, &bounds.low, &bounds.high, clip)
    }
}

/// `n` standard normal draws in f32 into `out` (replacing what it held):
/// SAC's reparameterisation noise and TD3's target smoothing.
pub fn standard_normal(n: usize, rng: &mut Rng, out: &mut Vec<f32>) {
    out.clear();
    out.extend((0..n).map(|_| math::standard_normal(rng) as f32));
}

/// The study's exploration scale for training episode `episode` (1-based):
/// ε = start − (start − end)·min(1, episode / decay).
pub fn epsilon(spec: &EpsilonSpec, episode: usize) -> f64 {
    spec.start - (spec.start - spec.end) * (episode as f64 / spec.decay).min(1.0)
}

/// `μ(s) + ε·noise` per component: the exploratory action, clipped to
/// `[low, high]` when `clip` is set. The study's code did not clip: the
/// environment clips the force it applies, and the replay buffer (and
/// MountainCar's action cost, −0.1·a²) sees the unclipped action.
pub fn explore(mean: &[f32], epsilon: f64, noise: &[f64], low: &[f32], high: &[f32], clip: bool) -> Vec<f32> {
    mean.iter()
        .zip(noise)
        .zip(low.iter().zip(high))
        .map(|((&m, &n), (&lo, &hi))| {
            let a = (f64::from(m) + epsilon * n) as f32;
            if clip {
                a.clamp(lo, hi)
            } else {
                a
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng;

    #[test]
    fn epsilon_decays_linearly_then_stays() {
        let spec = EpsilonSpec { start: 0.9, end: 0.2, decay: 300.0 };
        assert_eq!(epsilon(&spec, 0), 0.9);
        assert!((epsilon(&spec, 150) - 0.55).abs() < 1e-12);
        assert!((epsilon(&spec, 300) - 0.2).abs() < 1e-12);
        assert!((epsilon(&spec, 1000) - 0.2).abs() < 1e-12);
    }

    #[test]
    fn ou_follows_its_recursion_with_the_same_normal_draws() {
        let spec = OuSpec { mu: 0.5, sigma: 0.3, theta: 0.15 };
        let mut ou = OrnsteinUhlenbeck::new(&spec, 1);
        let (mut a, mut b) = (rng::seeded(3), rng::seeded(3));
        let mut x = 0.5;
        for _ in 0..50 {
            let n = math::standard_normal(&mut b);
            x += 0.15 * (0.5 - x) + 0.3 * n;
            assert!((ou.sample(&mut a)[0] - x).abs() < 1e-12);
        }
        ou.reset();
        assert_eq!(ou.state, [0.5]);
    }

    #[test]
    fn ou_stationary_variance_is_sigma2_over_2theta_minus_theta2() {
        // x_{t+1} − μ = (1 − θ)(x_t − μ) + σn ⇒ Var = σ² / (1 − (1 − θ)²).
        let spec = OuSpec { mu: 0.0, sigma: 0.3, theta: 0.15 };
        let mut ou = OrnsteinUhlenbeck::new(&spec, 1);
        let mut rng = rng::seeded(5);
        let draws: Vec<f64> = (0..200_000).map(|_| ou.sample(&mut rng)[0]).skip(1000).collect();
        let mean = draws.iter().sum::<f64>() / draws.len() as f64;
        let var = draws.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / draws.len() as f64;
        let expected = 0.09 / (1.0 - 0.85f64.powi(2));
        assert!(mean.abs() < 0.03, "mean {mean}");
        assert!((var / expected - 1.0).abs() < 0.05, "var {var} vs {expected}");
    }

    #[test]
    fn exploration_is_clipped_to_the_bounds() {
        let a = explore(&[1.9, -1.9, 0.0], 1.0, &[0.5, -0.5, 0.25], &[-2.0; 3], &[2.0; 3], true);
        assert_eq!(a, [2.0, -2.0, 0.25]);
        let a = explore(&[1.9, -1.9, 0.0], 1.0, &[0.5, -0.5, 0.25], &[-2.0; 3], &[2.0; 3], false);
        assert_eq!(a, [2.4, -2.4, 0.25]);
    }
}
