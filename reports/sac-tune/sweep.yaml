# The SAC question of docs/sac-search.md as a search instead of a grid: which
# learning rate (actor and critic), τ, batch size and temperature α (SAC's
# fixed one, SAC-autotune's initial one) learn Pendulum-v0 best, for SAC and
# SAC-autotune? 8 scrambled-Sobol points of the continuous ranges × the two
# algorithms = 16 configurations, judged on tuning seeds 0–2 by the mean over
# the seeds of the area under the test curve (the mean test return over every
# test phase so far: learning early counts, as in the grid's question), by
# successive halving over 20, 80 and 200 episodes (η 4: 16 → 4 → 1). The
# chosen configuration is then re-run on the held-out seeds 3–22; the grid's
# best on the same seeds is sweeps/sac-search-grid-best.yaml.
name: sac-tune
description: SAC and SAC-autotune on Pendulum-v0 — a successive-halving search over lr, τ, batch size and α, judged on held-out seeds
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
  scheduler: {min_episodes: 20, max_episodes: 200, eta: 4}
  final: {top: 1, seeds: 20}
report:
  final_return: {last_tests: 3}
  references:                 # the grid's best on the same held-out seeds, beside the chosen configuration
    - {label: "grid's best", file: ../reports/sac-search-grid-best/summary/tests.csv, metric: test_return, config: {}, runs: 20}
