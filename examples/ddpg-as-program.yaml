# The runs of ddpg.yaml, each trained by rlsweep itself as an external
# program: the command writes the run's RunSpec from the template and calls
# `rlsweep run` on it ({rlsweep} is this rlsweep executable); rlsweep then
# reads the CSVs that run wrote like any program's. Its report equals
# ddpg.yaml's byte for byte, run ids and configuration keys aside.
name: ddpg-twin-program   # its own folder (reports/ddpg-twin-program/) beside ddpg.yaml's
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
program:
  command:
    - sh
    - -c
    - >-
      printf '%s\n' 'env: {env}' 'algorithm: {algorithm}' 'seed: {seed}' 'episodes: {episodes}'
      'random_episodes: {random_episodes}' 'batch_size: {batch_size}' 'replay_min_size: {replay_min_size}'
      'actor_lr: {actor_lr}' 'critic_lr: {critic_lr}' 'soft_target_tau: {soft_target_tau}'
      'hidden: [{hidden}]' 'test: {{every_n_episode: {test.every_n_episode}, n_tests: {test.n_tests}}}'
      > spec.yaml && exec "{rlsweep}" run spec.yaml --out out
  metrics:
    format: csv
    path: "out/runs/*/episodes.csv"
    test_path: "out/runs/*/tests.csv"
    x: episode
    episode_return: return
    episode_steps: steps
    test_return: mean
    test_std: std
    test_min: min
    test_max: max
    test_steps: mean_steps
report:
  final_return: {last_tests: 2}
