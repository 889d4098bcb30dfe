# A tiny sweep for CI and for trying rlsweep out: every algorithm family and
# both replay buffers, short enough to finish in well under 2 minutes on 2 cores.
name: smoke
description: Smoke test — DDPG and SAC, uniform and prioritized replay, short Pendulum-v0 runs
env: Pendulum-v0
seeds: 3
grid:
  algorithm: [ddpg, sac]
  replay: [uniform, prioritized]
params:
  episodes: 12
  episode_max_len: 100
  random_episodes: 2
  batch_size: 32
  replay_min_size: 200
  actor_lr: 1e-3
  critic_lr: 1e-3
  soft_target_tau: 0.005
  hidden: [64, 64]
  test: {every_n_episode: 4, n_tests: 10}
report:
  final_return: {last_tests: 2}
