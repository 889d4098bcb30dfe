//! Exploration: Ornstein–Uhlenbeck and Gaussian noise, the study's ε schedule,
//! and [`Exploration`], the choice of one.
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

/// How an agent explores in training episodes.
#[derive(Debug, Clone)]
pub enum Exploration {
    /// The study's: μ(s) + ε·OU, ε on its schedule, one OU process per actor.
    Study { epsilon: EpsilonSpec, processes: Vec<OrnsteinUhlenbeck> },
    /// TD3's and D4PG's papers': μ(s) + Gaussian noise in units of the action scale.
    Gaussian(Gaussian),
}

impl Exploration {
    /// The study's ε-scaled OU noise for `actors` actors of `dim` action components.
    pub fn study(ou: &OuSpec, epsilon: &EpsilonSpec, dim: usize, actors: usize) -> Self {
        Exploration::Study { epsilon: epsilon.clone(), processes: vec![OrnsteinUhlenbeck::new(ou, dim); actors] }
    }

    /// At the start of every training episode (round): every process back to μ.
    pub fn reset(&mut self) {
        if let Exploration::Study { processes, .. } = self {
            processes.iter_mut().for_each(OrnsteinUhlenbeck::reset);
        }
    }

    /// The exploratory action of actor `actor` for deterministic action `mean`
    /// in training episode `episode` (1-based).
    pub fn explore(
        &mut self,
        mean: &[f32],
        actor: usize,
        episode: usize,
        bounds: &ActionBounds,
        clip: bool,
        rng: &mut Rng,
    ) -> Vec<f32> {
        match self {
            Exploration::Study { epsilon: schedule, processes } => {
                let eps = epsilon(schedule, episode);
                explore(mean, eps, processes[actor].sample(rng), &bounds.low, &bounds.high, clip)
            }
            Exploration::Gaussian(g) => g.explore(mean, bounds, clip, rng),
        }
    }
}

/// The OU processes' states (Gaussian noise has none).
impl Persist for Exploration {
    fn save(&self, w: &mut StateWriter) {
        if let Exploration::Study { processes, .. } = self {
            processes.iter().for_each(|p| p.save(w));
        }
    }

    fn restore(&mut self, r: &mut StateReader<'_>) -> Result<(), Corrupt> {
        if let Exploration::Study { processes, .. } = self {
            processes.iter_mut().try_for_each(|p| p.restore(r))?;
        }
        Ok(())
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
    fn each_actor_explores_with_its_own_ou_process_scaled_by_epsilon() {
        // Two actors interleaved: actor 0's actions are a lone process's with
        // the same draws, ε-scaled, and a reset sets both back to μ.
        let (ou, eps) =
            (OuSpec { mu: 0.1, sigma: 0.3, theta: 0.15 }, EpsilonSpec { start: 0.9, end: 0.2, decay: 300.0 });
        let bounds = ActionBounds { low: vec![-1.0; 2], high: vec![1.0; 2] };
        let (mut two, mut lone) = (Exploration::study(&ou, &eps, 2, 2), OrnsteinUhlenbeck::new(&ou, 2));
        let (mut r0, mut r1, mut same) = (rng::seeded(1), rng::seeded(2), rng::seeded(1));
        let mean = [0.25f32, -0.5];
        for episode in [1, 150, 400] {
            two.reset();
            lone.reset();
            for _ in 0..30 {
                let a = two.explore(&mean, 0, episode, &bounds, false, &mut r0);
                two.explore(&mean, 1, episode, &bounds, false, &mut r1);
                let want =
                    explore(&mean, epsilon(&eps, episode), lone.sample(&mut same), &bounds.low, &bounds.high, false);
                assert_eq!(a, want, "episode {episode}");
            }
        }
    }

    #[test]
    fn exploration_is_clipped_to_the_bounds() {
        let a = explore(&[1.9, -1.9, 0.0], 1.0, &[0.5, -0.5, 0.25], &[-2.0; 3], &[2.0; 3], true);
        assert_eq!(a, [2.0, -2.0, 0.25]);
        let a = explore(&[1.9, -1.9, 0.0], 1.0, &[0.5, -0.5, 0.25], &[-2.0; 3], &[2.0; 3], false);
        assert_eq!(a, [2.4, -2.4, 0.25]);
    }
}
