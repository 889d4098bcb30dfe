# The study's MountainCarContinuous-v0 comparison: DDPG, uniform vs
# prioritized replay, 20 runs each. Differences from the Pendulum table:
# batch 100, replay_min_size 1e4, episode_max_len 1000. Runs take ≈ 3–6
# minutes, so each writes a checkpoint every 10 episodes: a killed sweep
# resumes them there (the interval is not part of the run ids).
name: mountaincar
description: DDPG, uniform vs prioritized replay, on MountainCarContinuous-v0 (the study's table)
env: MountainCarContinuous-v0
seeds: 20
grid:
  replay: [uniform, prioritized]
params:
  algorithm: ddpg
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
  checkpoint: {every_n_episodes: 10}
report:
  final_return: {last_tests: 3}
  # The study's own curves (reports/study/), drawn beside each configuration it plotted.
  # No `runs`: its text says 20 runs, its figure captions 10, so no Welch's p is given.
  references:
    - {label: study, file: ../reports/study/mountaincarcontinuous-v0_ddpg_uniform_return.csv, metric: return, config: {replay: uniform}}
    - {label: study, file: ../reports/study/mountaincarcontinuous-v0_ddpg_uniform_running_mean_100.csv, metric: running_mean_100, config: {replay: uniform}}
    - {label: study, file: ../reports/study/mountaincarcontinuous-v0_ddpg_uniform_test.csv, metric: test_return, config: {replay: uniform}}
    - {label: study, file: ../reports/study/mountaincarcontinuous-v0_ddpg_prioritized_return.csv, metric: return, config: {replay: prioritized}}
    - {label: study, file: ../reports/study/mountaincarcontinuous-v0_ddpg_prioritized_running_mean_100.csv, metric: running_mean_100, config: {replay: prioritized}}
    - {label: study, file: ../reports/study/mountaincarcontinuous-v0_ddpg_prioritized_test.csv, metric: test_return, config: {replay: prioritized}}
