# SAC and SAC-autotune on Pendulum-v0 under the study's DDPG table (lr 1e-4,
# τ 0.001, batch 30), beside pendulum.yaml, whose SAC rows take lr 3e-4 and
# τ 0.005 from the study's SAC code: the two settings side by side, each with the
# study's SAC curves. With this table SAC lags the study's SAC by 40–60 episodes
# (docs/sac-search.md).
name: pendulum-sac-table
description: SAC and SAC-autotune, uniform vs prioritized replay, on Pendulum-v0 under the study's DDPG table
env: Pendulum-v0
seeds: 20
grid:
  algorithm: [sac, sac_autotune]
  replay: [uniform, prioritized]
params:                       # the study's Pendulum-v0 table, as pendulum.yaml's DDPG rows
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
  alpha: 0.2
  test: {every_n_episode: 10, n_tests: 100}
  prioritized: {alpha: 0.6, beta_start: 0.4, beta_frames: 100000, eps: 1e-5}
report:
  final_return: {last_tests: 3}
  references:
    - {label: study, file: ../reports/study/pendulum-v0_sac_uniform_return.csv, metric: return, config: {algorithm: sac, replay: uniform}}
    - {label: study, file: ../reports/study/pendulum-v0_sac_uniform_running_mean_100.csv, metric: running_mean_100, config: {algorithm: sac, replay: uniform}}
    - {label: study, file: ../reports/study/pendulum-v0_sac_uniform_test.csv, metric: test_return, config: {algorithm: sac, replay: uniform}}
    - {label: study, file: ../reports/study/pendulum-v0_sac_autotune_uniform_return.csv, metric: return, config: {algorithm: sac_autotune, replay: uniform}}
    - {label: study, file: ../reports/study/pendulum-v0_sac_autotune_uniform_running_mean_100.csv, metric: running_mean_100, config: {algorithm: sac_autotune, replay: uniform}}
    - {label: study, file: ../reports/study/pendulum-v0_sac_autotune_uniform_test.csv, metric: test_return, config: {algorithm: sac_autotune, replay: uniform}}
