# sweeps/sac-tune.yaml's search with TPE in place of the 8 Sobol points: the
# same space, seeds, objective and rungs; its first round is sac-tune's first 4
# Sobol points (× SAC and SAC-autotune: the same runs as sac-tune's), each later
# round 2 points proposed by TPE from every score before it, 8 points in all,
# each round halved over 20, 80 and 200 episodes (η 4). The chosen
# configuration is re-run on the held-out seeds 3–22, as sac-tune's.
name: sac-tune-tpe
description: SAC and SAC-autotune on Pendulum-v0 — sac-tune's search over lr, τ, batch size and α with TPE proposals after 4 Sobol points
env: Pendulum-v0
grid:
  algorithm: [sac, sac_autotune]
params:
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
  sampler: {tpe: {startup: 4, batch: 2}}
  seed: 0
  configurations: 8
  tuning_seeds: 3
  objective: area
  aggregate: mean
  scheduler: {min_episodes: 20, max_episodes: 200, eta: 4}
  final: {top: 1, seeds: 20}
report:
  final_return: {last_tests: 3}
