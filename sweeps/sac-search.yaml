# Which SAC settings reproduce the study's SAC and SAC-autotune test curves on
# Pendulum-v0? The study's hyperparameter table is DDPG's (lr 1e-4, τ 0.001,
# batch 30); its SAC code's defaults were lr 3e-4, τ 0.005, batch 256
# (reports/study/README.md). A small search over those: 2 algorithms × 2 learning
# rates (actor and critic together) × 2 τ × 2 batch sizes × 3 seeds = 48 runs of
# 200 episodes (the study's Pendulum length), tested every 20 episodes as the
# study's SAC figures were. Compare with the dashed study curves in the report.
name: sac-search
description: SAC and SAC-autotune on Pendulum-v0 — learning rate × τ × batch size, against the study's SAC curves
env: Pendulum-v0
seeds: 3
grid:
  algorithm: [sac, sac_autotune]
  actor_lr: [1e-4, 3e-4]
  soft_target_tau: [0.001, 0.005]
  batch_size: [30, 256]
params:                       # the study's Pendulum-v0 table, but for the axes above
  episodes: 200
  episode_max_len: 200
  random_episodes: 10
  replay_min_size: 2500
  replay_max_size: 1e6
  critic_lr: 1e-4
  weight_decay: 0
  discount: 0.99
  n_updates_per_step: 1
  hidden: [256, 256]
  alpha: 0.2
  test: {every_n_episode: 20, n_tests: 100}
overrides:
  - match: {actor_lr: [3e-4]}   # one learning rate for actor and critic
    set: {critic_lr: 3e-4}
report:
  final_return: {last_tests: 3}
  references:
    - {label: study, file: ../reports/study/pendulum-v0_sac_uniform_test.csv, metric: test_return, config: {algorithm: sac}}
    - {label: study, file: ../reports/study/pendulum-v0_sac_autotune_uniform_test.csv, metric: test_return, config: {algorithm: sac_autotune}}
