# The study's Pendulum-v0 comparison: DDPG vs SAC vs SAC with entropy autotune,
# uniform vs prioritized replay, 20 runs each (120 runs × 300 episodes).
name: pendulum
description: DDPG vs SAC vs SAC-autotune, uniform vs prioritized replay, on Pendulum-v0 (the study's table)
env: Pendulum-v0
seeds: 20
grid:
  algorithm: [ddpg, sac, sac_autotune]
  replay: [uniform, prioritized]
params:                       # the study's Pendulum-v0 table
  episodes: 300
  episode_max_len: 200
  random_episodes: 10
  batch_size: 30
  replay_min_size: 2500
  replay_max_size: 1e6
  actor_lr: 1e-4
  critic_lr: 1e-4
  weight_decay: 0
  discount: 0.99
  soft_target_tau: 0.001
  n_updates_per_step: 1
  hidden: [256, 256]
  test: {every_n_episode: 10, n_tests: 100}
  epsilon: {start: 0.9, end: 0.2, decay: 300}
  ou: {mu: 0, sigma: 0.3, theta: 0.15}
  prioritized: {alpha: 0.6, beta_start: 0.4, beta_frames: 100000, eps: 1e-5}
overrides:
  - match: {algorithm: [sac, sac_autotune]}
    set: {alpha: 0.2}
report:
  final_return: {last_tests: 3}
  # The study's own curves (reports/study/), drawn beside each configuration it plotted.
  # No `runs`: its text says 20 runs, its figure captions 10, so no Welch's p is given.
  references:
    - {label: study, file: ../reports/study/pendulum-v0_ddpg_uniform_return.csv, metric: return, config: {algorithm: ddpg, replay: uniform}}
    - {label: study, file: ../reports/study/pendulum-v0_ddpg_uniform_running_mean_100.csv, metric: running_mean_100, config: {algorithm: ddpg, replay: uniform}}
    - {label: study, file: ../reports/study/pendulum-v0_ddpg_uniform_test.csv, metric: test_return, config: {algorithm: ddpg, replay: uniform}}
    - {label: study, file: ../reports/study/pendulum-v0_ddpg_prioritized_return.csv, metric: return, config: {algorithm: ddpg, replay: prioritized}}
    - {label: study, file: ../reports/study/pendulum-v0_ddpg_prioritized_running_mean_100.csv, metric: running_mean_100, config: {algorithm: ddpg, replay: prioritized}}
    - {label: study, file: ../reports/study/pendulum-v0_ddpg_prioritized_test.csv, metric: test_return, config: {algorithm: ddpg, replay: prioritized}}
    - {label: study, file: ../reports/study/pendulum-v0_sac_uniform_return.csv, metric: return, config: {algorithm: sac, replay: uniform}}
    - {label: study, file: ../reports/study/pendulum-v0_sac_uniform_running_mean_100.csv, metric: running_mean_100, config: {algorithm: sac, replay: uniform}}
    - {label: study, file: ../reports/study/pendulum-v0_sac_uniform_test.csv, metric: test_return, config: {algorithm: sac, replay: uniform}}
    - {label: study, file: ../reports/study/pendulum-v0_sac_autotune_uniform_return.csv, metric: return, config: {algorithm: sac_autotune, replay: uniform}}
    - {label: study, file: ../reports/study/pendulum-v0_sac_autotune_uniform_running_mean_100.csv, metric: running_mean_100, config: {algorithm: sac_autotune, replay: uniform}}
    - {label: study, file: ../reports/study/pendulum-v0_sac_autotune_uniform_test.csv, metric: test_return, config: {algorithm: sac_autotune, replay: uniform}}
