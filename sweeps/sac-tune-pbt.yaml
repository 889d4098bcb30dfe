# sweeps/sac-tune.yaml's space and seeds with Population-Based Training in place
# of successive halving: its 8 Sobol points × SAC and SAC-autotune are the 16
# members (a population of 8 per algorithm), each on tuning seeds 0–2, ten
# generations of 20 episodes to 200; after each, the bottom 2 of each population
# copy one of its top 2 (the whole checkpoint of each seed's run) and explore lr,
# τ, the batch size and SAC's α (SAC-autotune's α is learnt: its initial value
# stays). Its budget is sac-tune-full.yaml's (16 × 3 × 200 episodes); its first
# generation's runs are sac-tune's first rung's. The best member's first
# configuration and schedule are replayed on the held-out seeds 3–22.
name: sac-tune-pbt
description: SAC and SAC-autotune on Pendulum-v0 — Population-Based Training over sac-tune's space (lr, τ, batch size, α), judged on held-out seeds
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
  scheduler: {pbt: {episodes: 200, interval: 20, quantile: 0.25, resample: 0.25, perturb: [0.8, 1.2]}}
  final: {top: 1, seeds: 20}
report:
  final_return: {last_tests: 3}
  references:                 # the grid's best on the same held-out seeds, beside the chosen configuration
    - {label: "grid's best", file: ../reports/sac-search-grid-best/summary/tests.csv, metric: test_return, config: {}, runs: 20}
