# The best configuration of the SAC grid (sweeps/sac-search.yaml, docs/sac-search.md)
# by the search's objective — the mean test return over every test phase, the
# area under the test curve: SAC with lr 3e-4 (actor and critic), τ 0.005,
# batch 256 — re-run on the held-out seeds of sweeps/sac-tune.yaml (seeds 3–22:
# the search tunes on seeds 0–2, as the grid was run), so the two are compared
# on the same seeds, none of which either was chosen on.
name: sac-search-grid-best
description: SAC Pendulum-v0 — the SAC grid's best configuration on the search's held-out seeds
env: Pendulum-v0
seeds: [3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22]
params:                       # sweeps/sac-search.yaml's, at its best grid point
  algorithm: sac
  actor_lr: 3e-4
  critic_lr: 3e-4
  soft_target_tau: 0.005
  batch_size: 256
  episodes: 200
  episode_max_len: 200
  random_episodes: 10
  replay_min_size: 2500
  replay_max_size: 1e6
  weight_decay: 0
  discount: 0.99
  n_updates_per_step: 1
  hidden: [256, 256]
  alpha: 0.2
  test: {every_n_episode: 20, n_tests: 100}
report:
  final_return: {last_tests: 3}
