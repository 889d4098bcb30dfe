# Past the study on MountainCarContinuous-v0, at its lengths: D4PG × both
# replays, exploring with the study's OU noise, and DDPG with the saturation
# guard on prioritized replay, beside the faithful DDPG (100 runs); D4PG with
# the paper's Gaussian exploration is beyond-mountaincar-gaussian.yaml. DDPG is sweeps/mountaincar.yaml's own settings, so
# its 40 runs are the committed reports/mountaincar/ runs, copied, not re-trained.
name: beyond-mountaincar
description: D4PG (with the study's OU exploration) × uniform, prioritized replay and DDPG with the saturation guard on prioritized replay, beside the study's DDPG, on MountainCarContinuous-v0 (300 episodes)
env: MountainCarContinuous-v0
seeds: 20
grid:
  algorithm: [ddpg, d4pg]
  replay: [uniform, prioritized]
  pre_activation_weight: [0, 1e-3]
exclude:
  - {algorithm: d4pg, pre_activation_weight: 1e-3}
  - {algorithm: ddpg, replay: uniform, pre_activation_weight: 1e-3}
params:
  episodes: 300
  episode_max_len: 1000
  random_episodes: 10
  batch_size: 100
  replay_min_size: 1e4
  replay_max_size: 1e6
  actor_lr: 1e-4
  critic_lr: 1e-4
  discount: 0.99
  soft_target_tau: 0.001
  hidden: [256, 256]
  test: {every_n_episode: 10, n_tests: 100}
  epsilon: {start: 0.9, end: 0.2, decay: 300}
  ou: {mu: 0, sigma: 0.3, theta: 0.15}
  clip_exploration: false
  checkpoint: {every_n_episodes: 10}
overrides:
  - match: {algorithm: [d4pg]}
    set: {exploration_noise: 0.3, d4pg: {v_min: -50, v_max: 100, exploration: ou}}
report:
  final_return: {last_tests: 3}
  notes:
    - >-
      Settings: the study's MountainCarContinuous-v0 table for every run (lr 1e-4, τ 0.001,
      batch 100, hidden 256×256, 10 random episodes, updates from 10,000 transitions,
      1,000-step episodes, exploratory actions stored unclipped), as sweeps/mountaincar.yaml;
      the DDPG runs are that committed folder's. D4PG has the paper's 51 atoms, 5-step
      returns and one actor, on a support of [−50, 100] (the car's discounted returns:
      −0.1·a² per step, +100 at the goal); it explores with the study's DDPG noise, ε·OU
      (d4pg.exploration: ou), so that D4PG's critic is compared with DDPG's on the same data
      collection. With the paper's Gaussian noise (σ 0.3, beyond-mountaincar-gaussian.yaml,
      whose D4PG differs from this one in the exploration alone) it never reaches the goal.
    - >-
      The saturation guard (pre_activation_weight 1e-3) adds 1e-3 · mean ‖x‖² of the
      actor's pre-tanh output x to DDPG's actor loss; everything else is the faithful DDPG's.
  references:
    - {label: study, file: ../reports/study/mountaincarcontinuous-v0_ddpg_uniform_test.csv, metric: test_return, config: {algorithm: ddpg, replay: uniform, pre_activation_weight: 0}}
    - {label: study, file: ../reports/study/mountaincarcontinuous-v0_ddpg_prioritized_test.csv, metric: test_return, config: {algorithm: ddpg, replay: prioritized, pre_activation_weight: 0}}
