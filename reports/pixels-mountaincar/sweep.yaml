# The study's other suggestion: MountainCarContinuous-v0 from pictures (64 × 64,
# 3 stacked RGB frames, action repeat 4), by D4PG exploring with the study's OU
# noise (the configuration of beyond-mountaincar.yaml that reaches the goal from
# the state), the study's learning rates and τ. Each run is about an hour on one
# core: the folder gathers complete runs over sessions.
name: pixels-mountaincar
description: D4PG with the study's OU exploration from 64 × 64 pictures (3 stacked frames, action repeat 4) on MountainCarContinuous-v0
env: MountainCarContinuous-v0
seeds: 10
params:
  algorithm: d4pg
  observation: pixels
  pixels: {action_repeat: 4}
  episodes: 100
  episode_max_len: 1000
  random_episodes: 10
  batch_size: 100
  replay_min_size: 2500
  replay_max_size: 1e5
  actor_lr: 1e-4
  critic_lr: 1e-4
  discount: 0.99
  soft_target_tau: 0.001
  hidden: [256, 256]
  test: {every_n_episode: 10, n_tests: 10}
  epsilon: {start: 0.9, end: 0.2, decay: 300}
  ou: {mu: 0, sigma: 0.3, theta: 0.15}
  exploration_noise: 0.3
  d4pg: {v_min: -50, v_max: 100, exploration: ou}
  clip_exploration: false
  checkpoint: {every_n_episodes: 5}
report:
  final_return: {last_tests: 3}
  notes:
    - >-
      Settings: beyond-mountaincar.yaml's D4PG (51 atoms on [−50, 100], 5-step returns, one
      actor, ε·OU exploration, lr 1e-4, τ 0.001, batch 100, hidden 256×256, actions stored
      unclipped) on 64 × 64 RGB pictures, 3 stacked, each action applied 4 times (250 agent
      steps an episode at most), with updates from 2,500 transitions after 10 random
      episodes, 100 episodes.
