# A small sweep for trying rlsweep out: both algorithm families and both
# replay buffers, 4 seeds, 20 episodes of Pendulum-v0 — about 10 s on 2 cores.
# Learning rates and τ are raised from the study's so that the runs learn
# within 4,000 steps (DDPG ≈ −150, SAC ≈ −250 at the end, from ≈ −1400).
# Its 4-seed baseline (sweeps/baselines/smoke.json) is kept as a weak gate to
# compare with sweeps/gate.yaml: `cargo xtask gate-audit` audits both.
name: smoke
description: Smoke test — DDPG and SAC, uniform and prioritized replay, 20 Pendulum-v0 episodes
env: Pendulum-v0
seeds: 4
grid:
  algorithm: [ddpg, sac]
  replay: [uniform, prioritized]
params:
  episodes: 20
  episode_max_len: 200
  random_episodes: 2
  batch_size: 64
  replay_min_size: 400
  actor_lr: 2e-3
  critic_lr: 2e-3
  soft_target_tau: 0.01
  hidden: [64, 64]
  test: {every_n_episode: 4, n_tests: 10}
report:
  final_return: {last_tests: 2}
