# D4PG on MountainCarContinuous-v0 exploring with the paper's Gaussian noise
# (σ 0.3), both replays, 2 seeds: the diagnostic beside beyond-mountaincar.yaml,
# whose D4PG differs from this one in d4pg.exploration alone. A run that never
# reaches the goal is 300 full episodes (≈ 290,000 updates), 25 minutes or more.
name: beyond-mountaincar-gaussian
description: D4PG with the paper's Gaussian exploration × uniform, prioritized replay on MountainCarContinuous-v0 (300 episodes), beside beyond-mountaincar's D4PG with the study's OU noise
env: MountainCarContinuous-v0
seeds: 2
grid:
  algorithm: [d4pg]
  replay: [uniform, prioritized]
params:
  episodes: 300
  episode_max_len: 1000
  random_episodes: 10
  batch_size: 100
  replay_min_size: 1e4
  replay_max_size: 1e6
  actor_lr: 1e-4
  critic_lr: 1e-4
  discount: 0.99
  soft_target_tau: 0.001
  hidden: [256, 256]
  test: {every_n_episode: 10, n_tests: 100}
  epsilon: {start: 0.9, end: 0.2, decay: 300}
  ou: {mu: 0, sigma: 0.3, theta: 0.15}
  clip_exploration: false
  checkpoint: {every_n_episodes: 10}
  exploration_noise: 0.3
  d4pg: {v_min: -50, v_max: 100}
report:
  final_return: {last_tests: 3}
  notes:
    - >-
      Settings: beyond-mountaincar.yaml's D4PG (the study's MountainCarContinuous-v0 table,
      51 atoms on [−50, 100], 5-step returns, one actor), exploring with the paper's Gaussian
      noise of σ 0.3 per step in place of the study's ε·OU.
