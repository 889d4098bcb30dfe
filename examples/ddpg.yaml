# A small built-in DDPG sweep — the twin of ddpg-as-program.yaml, which runs
# the same runs through `rlsweep run` as an external program. Their reports
# agree byte for byte, run ids and configuration keys aside (a test checks it).
name: ddpg-twin
description: DDPG on Pendulum-v0, 12 episodes, 3 seeds × 2 actor learning rates
env: Pendulum-v0
seeds: 3
grid:
  actor_lr: [1.0e-3, 2.0e-3]
params:
  algorithm: ddpg
  episodes: 12
  random_episodes: 2
  batch_size: 32
  replay_min_size: 400
  critic_lr: 2.0e-3
  soft_target_tau: 0.01
  hidden: [32, 32]
  test: {every_n_episode: 4, n_tests: 3}
report:
  final_return: {last_tests: 2}
