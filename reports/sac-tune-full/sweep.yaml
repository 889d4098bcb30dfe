# sweeps/sac-tune.yaml's 16 configurations (the same 8 Sobol points × SAC and
# SAC-autotune) without pruning: every one on tuning seeds 0–2 at the full 200
# episodes — the grid over the search's own space, a method to compare the
# successive-halving search with at ≈ 4.7× its tuning budget. Chosen by the same
# objective (the area under the test curve, the mean over the seeds) and re-run
# on the same held-out seeds 3–22. sac-tune's three 200-episode tuning runs are
# among its runs (the same specs, so the same ids).
name: sac-tune-full
description: SAC and SAC-autotune on Pendulum-v0 — sac-tune's 16 configurations without pruning, each at 200 episodes on the tuning seeds, the best judged on held-out seeds
env: Pendulum-v0
grid:
  algorithm: [sac, sac_autotune]
params:                       # sweeps/sac-search.yaml's, but for the searched fields
  episode_max_len: 200
  random_episodes: 10
  replay_min_size: 2500
  replay_max_size: 1e6
  weight_decay: 0
  discount: 0.99
  n_updates_per_step: 1
  hidden: [256, 256]
  test: {every_n_episode: 20, n_tests: 100}
search:
  space:
    lr: {log_uniform: [1e-4, 1e-3], set: [actor_lr, critic_lr]}
    soft_target_tau: {log_uniform: [0.001, 0.02]}
    batch_size: {int: [32, 256]}
    alpha: {log_uniform: [0.05, 0.5]}
  sampler: sobol
  seed: 0
  configurations: 8
  tuning_seeds: 3
  objective: area
  aggregate: mean
  scheduler: {min_episodes: 200, max_episodes: 200}
  final: {top: 1, seeds: 20}
report:
  final_return: {last_tests: 3}
  references:                 # the grid's best on the same held-out seeds, beside the chosen configuration
    - {label: "grid's best", file: ../reports/sac-search-grid-best/summary/tests.csv, metric: test_return, config: {}, runs: 20}
