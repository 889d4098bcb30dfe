# Past the study, at its lengths: DDPG, TD3, SAC and D4PG, and DDPG with the
# saturation guard, × both replays on Pendulum-v0 (100 runs). DDPG and SAC are
# sweeps/pendulum.yaml's own settings, so their runs (seeds 0–9) are the
# committed reports/pendulum/ runs, copied, not re-trained.
name: beyond-pendulum
description: DDPG, TD3, SAC, D4PG and DDPG with the saturation guard, uniform vs prioritized replay, on Pendulum-v0 (300 episodes)
env: Pendulum-v0
seeds: 10
grid:
  algorithm: [ddpg, td3, sac, d4pg]
  replay: [uniform, prioritized]
  pre_activation_weight: [0, 1e-3]
exclude:
  - {algorithm: [td3, sac, d4pg], pre_activation_weight: 1e-3}
params:                       # the study's Pendulum-v0 table, as sweeps/pendulum.yaml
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
  test: {every_n_episode: 10, n_tests: 100}
  epsilon: {start: 0.9, end: 0.2, decay: 300}
  ou: {mu: 0, sigma: 0.3, theta: 0.15}
  prioritized: {alpha: 0.6, beta_start: 0.4, beta_frames: 100000, eps: 1e-5}
overrides:
  - match: {algorithm: [ddpg]}
    set: {clip_exploration: false}
  - match: {algorithm: [sac]}
    set: {alpha: 0.2, actor_lr: 3e-4, critic_lr: 3e-4, soft_target_tau: 0.005}
  - match: {algorithm: [td3, d4pg]}
    set: {actor_lr: 3e-4, critic_lr: 3e-4, soft_target_tau: 0.005}
  - match: {algorithm: [d4pg]}
    set: {d4pg: {v_min: -1500, v_max: 0}}
report:
  final_return: {last_tests: 3}
  notes:
    - >-
      Settings. DDPG and SAC are sweeps/pendulum.yaml's (the study's table; SAC's learning
      rates and τ from the study's SAC code), and their runs here are that committed
      folder's seeds 0–9. TD3 and D4PG take the learning rates 3e-4 and τ 0.005 of TD3's
      code (with which their learning checks, cargo xtask learn td3-pendulum and
      d4pg-pendulum, reach about −145 by episode 100), everything else from the table:
      batch 30, hidden 256×256, 300 episodes. TD3 keeps its paper's policy delay 2 and
      target smoothing (σ 0.2, clip 0.5) and explores with Gaussian noise σ 0.1, as D4PG
      does. D4PG has the paper's 51 atoms, 5-step returns and one actor, on a support of
      [−1500, 0] (Pendulum's discounted returns lie in [−1630, 0]).
    - >-
      The saturation guard (pre_activation_weight 1e-3) adds 1e-3 · mean ‖x‖² of the
      actor's pre-tanh output x to DDPG's actor loss; everything else is the faithful DDPG's.
  references:
    - {label: study, file: ../reports/study/pendulum-v0_ddpg_uniform_test.csv, metric: test_return, config: {algorithm: ddpg, replay: uniform, pre_activation_weight: 0}}
    - {label: study, file: ../reports/study/pendulum-v0_ddpg_prioritized_test.csv, metric: test_return, config: {algorithm: ddpg, replay: prioritized, pre_activation_weight: 0}}
