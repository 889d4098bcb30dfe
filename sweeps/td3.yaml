# Past the study: all four algorithms on Pendulum-v0 with both replay buffers,
# the study's table otherwise (160 runs).
name: td3
description: DDPG, TD3, SAC and SAC-autotune, uniform vs prioritized replay, on Pendulum-v0
env: Pendulum-v0
seeds: 20
grid:
  algorithm: [ddpg, td3, sac, sac_autotune]
  replay: [uniform, prioritized]
params:
  episodes: 300
  batch_size: 30
  replay_min_size: 2500
  actor_lr: 1e-4
  critic_lr: 1e-4
  soft_target_tau: 0.001
  hidden: [256, 256]
  test: {every_n_episode: 10, n_tests: 100}
overrides:
  - match: {algorithm: [sac, sac_autotune]}
    set: {alpha: 0.2}
  - match: {algorithm: td3}
    set: {policy_delay: 2, target_noise: 0.2, target_noise_clip: 0.5, exploration_noise: 0.1}
report:
  final_return: {last_tests: 3}
