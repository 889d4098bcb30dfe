# The study's MountainCarContinuous-v0 comparison: DDPG, uniform vs
# prioritized replay, 20 runs each. Differences from the Pendulum table:
# batch 100, replay_min_size 1e4, episode_max_len 1000. Runs take ≈ 3–6
# minutes, so each writes a checkpoint every 10 episodes: a killed sweep
# resumes them there (the interval is not part of the run ids).
name: mountaincar
description: DDPG, uniform vs prioritized replay, on MountainCarContinuous-v0 (the study's table and its code's unclipped exploration)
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
  # As the study's code: the exploratory action μ(s) + ε·OU is stored unclipped (the car
  # applies clip(a, −1, 1) as force, its cost −0.1·a² is of the unclipped a). Clipped, the
  # critic never sees that pushing past the bound only costs. In a 4-seed trial (150
  # episodes, both replays, clipped and not) one clipped prioritized run locked at −100
  # from episode 90 on: its test action was ±1.0 exactly at every step (−0.1 × 1,000 to 13
  # digits), tanh saturated in float32, where 1 − tanh² = 0 and the actor's gradient is
  # exactly zero for good. Two clipped uniform runs swung between −100 and 90; all 8
  # unclipped runs held 87–94 from episode 110 (the same seed unclipped recovered to 94).
  # Unclipped, the lock is rarer: none of the 40 runs here (an earlier trajectory version's
  # prioritized seed 10 locked from episode 40).
  clip_exploration: false
  checkpoint: {every_n_episodes: 10}
report:
  final_return: {last_tests: 3}
  notes:
    - >-
      Settings: the study's MountainCarContinuous-v0 table. DDPG with actor and critic lr 1e-4,
      τ 0.001, batch 100, hidden 256×256, γ 0.99, a replay of 1e6 with updates from 10,000
      transitions, one update per step, 10 random episodes, OU noise (σ 0.3, θ 0.15) scaled
      by ε from 0.9 to 0.2 over 300 episodes, episodes of at most 1,000 steps, a test phase of
      100 deterministic episodes every 10 episodes.
    - >-
      Conventions the study leaves open, as this sweep sets them. The exploratory action is
      stored unclipped, as the study's code did (clip_exploration false): the environment
      applies clip(a, −1, 1) as the force and charges −0.1·a² of the unclipped action. With
      the clip, a 4-seed trial locked one prioritized run at −100 from episode 90 on: full
      throttle at every step, its actor's tanh saturated to ±1.0 in float32, where the
      policy gradient is exactly zero; unclipped, the same seed recovered. Unclipped, the
      lock is rarer: none of these 40 runs locks. What fails here is exploration:
      prioritized replay's seed 12 reaches the goal in 1 of its 300 episodes (episode 12)
      and settles on a small steady push that never gets there (−17.7), so that
      configuration's final test return is 86.5 ± 25.0 (the other 19 runs: 91.9 ± 4.8);
      its IQM, which discounts such a run, is 93.0. With uniform replay three seeds (3, 8,
      9) end at 48–71, below the rest's ≈ 91. Prioritized replay anneals β from 0.4 to 1
      over 100,000 environment steps, as the study's schedule: about the first 100
      episodes while the car does not reach the goal.
  # The study's own curves (reports/study/), drawn beside each configuration it plotted.
  # No `runs`: its text says 20 runs, its figure captions 10, so no Welch's p is given.
  references:
    - {label: study, file: ../reports/study/mountaincarcontinuous-v0_ddpg_uniform_return.csv, metric: return, config: {replay: uniform}}
    - {label: study, file: ../reports/study/mountaincarcontinuous-v0_ddpg_uniform_running_mean_100.csv, metric: running_mean_100, config: {replay: uniform}}
    - {label: study, file: ../reports/study/mountaincarcontinuous-v0_ddpg_uniform_test.csv, metric: test_return, config: {replay: uniform}}
    - {label: study, file: ../reports/study/mountaincarcontinuous-v0_ddpg_prioritized_return.csv, metric: return, config: {replay: prioritized}}
    - {label: study, file: ../reports/study/mountaincarcontinuous-v0_ddpg_prioritized_running_mean_100.csv, metric: running_mean_100, config: {replay: prioritized}}
    - {label: study, file: ../reports/study/mountaincarcontinuous-v0_ddpg_prioritized_test.csv, metric: test_return, config: {replay: prioritized}}
