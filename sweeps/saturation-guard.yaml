# Which saturation guard: the MountainCarContinuous-v0 case where DDPG's actor
# saturates (the study's table with the exploratory action clipped, prioritized
# replay, 150 episodes), unguarded, with the pre-tanh penalty and with inverted
# gradients (12 runs; docs/saturation-guard.md).
name: saturation-guard
description: DDPG on MountainCarContinuous-v0 with clipped exploration, prioritized replay — no guard, the pre-tanh penalty, inverted gradients
env: MountainCarContinuous-v0
seeds: 4
grid:
  pre_activation_weight: [0, 1e-3]
  inverted_gradients: [false, true]
exclude:
  - {pre_activation_weight: 1e-3, inverted_gradients: true}
params:
  algorithm: ddpg
  replay: prioritized
  episodes: 150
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
  clip_exploration: true
report:
  final_return: {last_tests: 3}
