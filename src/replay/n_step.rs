//! N-step transitions assembled from one episode's steps (D4PG, after
//! Sutton 1988 and Mnih et al. 2016): (s_t, a_t, R_t, s_{t+m}, d, γ^m) with
//! R_t = Σ_{i<m} γ^i r_{t+i} and m = n, or fewer where the episode ends
//! first. At a terminal state the transitions still waiting end there
//! (d = 1, no bootstrap); at a time limit they bootstrap from the last
//! state with γ^m of their own m (a truncation is not a terminal state).
//! With n = 1 every step is handed on at once as it was taken.

use super::{ReplayBuffer, Transition};

/// The last < n steps of the current episode, waiting for their n-th.
#[derive(Debug, Clone)]
pub struct NStep {
    n: usize,
    discount: f64,
    obs_dim: usize,
    action_dim: usize,
    /// The window's states, actions and rewards: a ring of n slots.
    obs: Vec<f32>,
    actions: Vec<f32>,
    rewards: Vec<f64>,
    /// Slot of the oldest waiting step, and how many wait.
    first: usize,
    waiting: usize,
}

impl NStep {
    /// Transitions of `n` ≥ 1 steps discounted by `discount` (γ).
    pub fn new(n: usize, discount: f64, obs_dim: usize, action_dim: usize) -> Self {
        assert!(n >= 1, "n-step transitions need n ≥ 1");
        NStep {
            n,
            discount,
            obs_dim,
            action_dim,
            obs: vec![0.0; n * obs_dim],
            actions: vec![0.0; n * action_dim],
            rewards: vec![0.0; n],
            first: 0,
            waiting: 0,
        }
    }

    /// One step (s, a, r, s') of the episode, `terminated` where s' is
    /// terminal: stores into `buffer` every transition it completes, oldest first.
    pub fn step(
        &mut self,
        obs: &[f32],
        action: &[f32],
        reward: f64,
        next_obs: &[f32],
        terminated: bool,
        buffer: &mut dyn ReplayBuffer,
    ) {
        let slot = (self.first + self.waiting) % self.n;
        self.obs[slot * self.obs_dim..(slot + 1) * self.obs_dim].copy_from_slice(obs);
        self.actions[slot * self.action_dim..(slot + 1) * self.action_dim].copy_from_slice(action);
        self.rewards[slot] = reward;
        self.waiting += 1;
        if terminated {
            while self.waiting > 0 {
                self.emit(next_obs, true, buffer);
            }
        } else if self.waiting == self.n {
            self.emit(next_obs, false, buffer);
        }
    }

    /// The episode ended with s' = `last_obs` (at a time limit, or at a
    /// terminal state already handled): every waiting step bootstraps from it.
    pub fn end_episode(&mut self, last_obs: &[f32], buffer: &mut dyn ReplayBuffer) {
        while self.waiting > 0 {
            self.emit(last_obs, false, buffer);
        }
    }

    /// The oldest waiting step's transition to `next_obs`, over every waiting step.
    fn emit(&mut self, next_obs: &[f32], done: bool, buffer: &mut dyn ReplayBuffer) {
        // R = Σ γ^i r_i from the oldest, in f64; γ^m by repeated products (no powi).
        let (mut ret, mut gamma_m) = (0.0, 1.0);
        for i in 0..self.waiting {
            ret += gamma_m * self.rewards[(self.first + i) % self.n];
            gamma_m *= self.discount;
        }
        let slot = self.first;
        buffer.push(Transition {
            obs: &self.obs[slot * self.obs_dim..(slot + 1) * self.obs_dim],
            action: &self.actions[slot * self.action_dim..(slot + 1) * self.action_dim],
            reward: ret as f32,
            next_obs,
            done,
            discount: gamma_m as f32,
        });
        self.first = (self.first + 1) % self.n;
        self.waiting -= 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::checkpoint::{Corrupt, Persist, StateReader, StateWriter};
    use crate::replay::Batch;
    use crate::rng::Rng;

    /// (s, a, R, s', d, γ^m) of every transition stored.
    type Stored = (f32, f32, f32, f32, bool, f32);

    #[derive(Default)]
    struct Recorder(Vec<Stored>);

    impl Persist for Recorder {
        fn save(&self, _: &mut StateWriter) {}
        fn restore(&mut self, _: &mut StateReader<'_>) -> Result<(), Corrupt> {
            Ok(())
        }
    }

    impl ReplayBuffer for Recorder {
        fn push(&mut self, t: Transition<'_>) {
            self.0.push((t.obs[0], t.action[0], t.reward, t.next_obs[0], t.done, t.discount));
        }
        fn len(&self) -> usize {
            self.0.len()
        }
        fn capacity(&self) -> usize {
            usize::MAX
        }
        fn bytes(&self) -> usize {
            0
        }
        fn sample(&mut self, _: usize, _: &mut Rng, _: &mut Batch) {}
        fn update_priorities(&mut self, _: &[usize], _: &[f32]) {}
    }

    /// An episode of `rewards` through states 0, 1, 2, … (s_t = t, a_t = 10 t),
    /// ending terminal or truncated.
    fn episode(n: usize, gamma: f64, rewards: &[f64], terminated: bool) -> Vec<Stored> {
        let mut assembler = NStep::new(n, gamma, 1, 1);
        let mut out = Recorder::default();
        for (t, &r) in rewards.iter().enumerate() {
            let last = t + 1 == rewards.len();
            let (s, s2) = (t as f32, (t + 1) as f32);
            assembler.step(&[s], &[10.0 * s], r, &[s2], terminated && last, &mut out);
        }
        assembler.end_episode(&[rewards.len() as f32], &mut out);
        out.0
    }

    /// The definition, transition by transition: R_t = Σ_{i<m} γ^i r_{t+i},
    /// m = min(n, T − t), s' = s_{t+m}, d only where s_{t+m} is terminal.
    fn by_definition(n: usize, gamma: f64, rewards: &[f64], terminated: bool) -> Vec<Stored> {
        let len = rewards.len();
        (0..len)
            .map(|t| {
                let m = n.min(len - t);
                let ret: f64 = (0..m).map(|i| gamma.powi(i as i32) * rewards[t + i]).sum();
                let done = terminated && t + m == len;
                (t as f32, 10.0 * t as f32, ret as f32, (t + m) as f32, done, gamma.powi(m as i32) as f32)
            })
            .collect()
    }

    #[test]
    fn transitions_follow_the_definition_at_terminal_states_and_time_limits() {
        let rewards = [1.0, -2.0, 0.5, 3.0, -1.25, 4.0, 0.75];
        for n in [1, 2, 3, 5, 7, 9] {
            for terminated in [false, true] {
                let got = episode(n, 0.9, &rewards, terminated);
                let want = by_definition(n, 0.9, &rewards, terminated);
                assert_eq!(got.len(), want.len(), "n {n}: one transition per step");
                for (g, w) in got.iter().zip(&want) {
                    assert_eq!((g.0, g.1, g.3, g.4), (w.0, w.1, w.3, w.4), "n {n}, terminated {terminated}");
                    assert!((g.2 - w.2).abs() <= 1e-6 * w.2.abs().max(1.0), "R: {g:?} vs {w:?}");
                    assert!((g.5 - w.5).abs() <= 1e-7, "γ^m: {g:?} vs {w:?}");
                }
            }
        }
    }

    #[test]
    fn one_step_transitions_are_the_steps_as_taken() {
        let got = episode(1, 0.99, &[-3.5, 2.25, -0.125], true);
        let gamma = 0.99f64 as f32;
        assert_eq!(
            got,
            [
                (0.0, 0.0, -3.5, 1.0, false, gamma),
                (1.0, 10.0, 2.25, 2.0, false, gamma),
                (2.0, 20.0, -0.125, 3.0, true, gamma)
            ]
        );
    }

    #[test]
    fn a_terminal_state_stops_the_sum_and_the_next_episode_starts_empty() {
        let mut assembler = NStep::new(3, 0.5, 1, 1);
        let mut out = Recorder::default();
        // 0 → 1 → 2 (terminal): R_0 = 1 + 0.5·2, R_1 = 2.
        assembler.step(&[0.0], &[0.0], 1.0, &[1.0], false, &mut out);
        assert!(out.0.is_empty(), "waits for its n-th step");
        assembler.step(&[1.0], &[1.0], 2.0, &[2.0], true, &mut out);
        assembler.end_episode(&[2.0], &mut out);
        assert_eq!(out.0, [(0.0, 0.0, 2.0, 2.0, true, 0.25), (1.0, 1.0, 2.0, 2.0, true, 0.5)]);
        // The next episode's first transition sums none of the last episode's rewards.
        assembler.step(&[5.0], &[5.0], 4.0, &[6.0], false, &mut out);
        assembler.end_episode(&[6.0], &mut out);
        assert_eq!(out.0[2], (5.0, 5.0, 4.0, 6.0, false, 0.5));
    }
}
