# The regression gate of `cargo xtask test`: all four algorithms × both replay
# buffers on short Pendulum-v0 runs, with raised learning rates so that they
# learn within 8,000 steps (from ≈ −1300 at the first test phase to ≈ −150),
# and enough seeds that the check sees a drop of 15% of that: with 40 seeds
# the minimum detectable drop (α 0.01, power 0.9) is 1–12% of each
# configuration's learning span (TD3 with uniform replay, the slowest learner
# here, whose seeds that never swing up make it the widest; at 24 seeds it
# was 19%). Shorter runs leave more seeds mid-swing-up and cost power.
# ≈ 4 minutes on 2 cores.
name: gate
description: Regression gate — DDPG, TD3, SAC, SAC-autotune × uniform, prioritized replay, 40 seeds of 40 Pendulum-v0 episodes
env: Pendulum-v0
seeds: 40
grid:
  algorithm: [ddpg, td3, sac, sac_autotune]
  replay: [uniform, prioritized]
params:
  episodes: 40
  episode_max_len: 200
  random_episodes: 2
  batch_size: 64
  replay_min_size: 400
  actor_lr: 2e-3
  critic_lr: 2e-3
  alpha_lr: 2e-3
  soft_target_tau: 0.01
  hidden: [64, 64]
  test: {every_n_episode: 4, n_tests: 10}
report:
  final_return: {last_tests: 3}
