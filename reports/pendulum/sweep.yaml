# The study's Pendulum-v0 comparison: DDPG vs SAC vs SAC with entropy autotune,
# uniform vs prioritized replay, 20 runs each (120 runs × 300 episodes).
name: pendulum
description: DDPG vs SAC vs SAC-autotune, uniform vs prioritized replay, on Pendulum-v0 (the study's table; SAC's learning rates and τ from its code)
env: Pendulum-v0
seeds: 20
grid:
  algorithm: [ddpg, sac, sac_autotune]
  replay: [uniform, prioritized]
params:                       # the study's Pendulum-v0 table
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
  # As the study's code: DDPG's exploratory action is stored unclipped (the pendulum
  # clips the torque it applies). On Pendulum it makes no difference a trial could see
  # (4 seeds × both replays × 200 episodes: within the seeds' spread at every test
  # phase); on MountainCar it does (mountaincar.yaml). SAC's actions are in bounds.
  - match: {algorithm: [ddpg]}
    set: {clip_exploration: false}
  # SAC as the study ran it: learning rates and τ from its SAC code's defaults,
  # the rest from its table. The search in docs/sac-search.md (sweeps/sac-search.yaml,
  # 3 seeds × 200 episodes against the study's SAC test curves) finds τ decisive:
  # with τ 0.005 and lr 3e-4 SAC-autotune is at −151 ± 11 by episode 60 (study
  # −153 ± 8) and SAC at −150 ± 11 (study −167 ± 53); with the table's τ 0.001 both
  # are still at −700 … −1,160 there. Batch 30 (the table's) and 256 (the code's)
  # are alike at those settings (RMS gap to the study over episodes 20–200:
  # autotune 65 vs 77, SAC 143 vs 96, the gap mostly episode 20, far off for every
  # setting); the study's text says SAC's batch was decreased for speed, so the
  # table's 30 is kept. sweeps/pendulum-sac-table.yaml runs SAC on the DDPG table.
  - match: {algorithm: [sac, sac_autotune]}
    set: {alpha: 0.2, actor_lr: 3e-4, critic_lr: 3e-4, soft_target_tau: 0.005}
report:
  final_return: {last_tests: 3}
  notes:
    - >-
      Settings. DDPG runs on the study's Pendulum-v0 table: actor and critic lr 1e-4, τ 0.001,
      batch 30, hidden 256×256, γ 0.99, replay of 1e6 with updates from 2,500 transitions,
      one update per step, 10 random episodes, OU noise (σ 0.3, θ 0.15) scaled by ε from 0.9
      to 0.2 over 300 episodes, a test phase of 100 deterministic episodes every 10 episodes.
      SAC and SAC-autotune take lr 3e-4 (actor and critic) and τ 0.005 from the study's SAC
      code (its defaults), α 0.2 (SAC's fixed α, autotune's initial one) from both, and
      everything else, batch 30 included, from the table. With the table's τ 0.001 the SAC
      curves lag the study's by 40–60 episodes (docs/sac-search.md; sweeps/pendulum-sac-table.yaml).
    - >-
      Conventions the study leaves open, as this sweep sets them. Runs are 300 episodes (the
      table), the study's Pendulum curves stop at 200. Prioritized replay anneals β from 0.4
      over 100,000 frames, as the study's schedule, so on these 60,000-step runs β ends at
      0.76, never 1. SAC-autotune's entropy target, −|A| = −1, is applied to log π of the
      action scaled to the torque bounds [−2, 2] (as the study's and pranz24's code); SB3
      and Spinning Up apply it to the [−1, 1] action, which is target_entropy −1 + ln 2 ≈
      −0.307 here and gives the same curve (docs/sac-search.md). DDPG's exploratory action
      μ(s) + ε·OU is stored unclipped, as the study's code did (clip_exploration false; the
      pendulum clips the torque it applies, and its cost uses the clipped torque); clipping
      it made no difference a 4-seed trial could see here, unlike on MountainCar.
  # The study's own curves (reports/study/), drawn beside each configuration it plotted.
  # No `runs`: its text says 20 runs, its figure captions 10, so no Welch's p is given.
  references:
    - {label: study, file: ../reports/study/pendulum-v0_ddpg_uniform_return.csv, metric: return, config: {algorithm: ddpg, replay: uniform}}
    - {label: study, file: ../reports/study/pendulum-v0_ddpg_uniform_running_mean_100.csv, metric: running_mean_100, config: {algorithm: ddpg, replay: uniform}}
    - {label: study, file: ../reports/study/pendulum-v0_ddpg_uniform_test.csv, metric: test_return, config: {algorithm: ddpg, replay: uniform}}
    - {label: study, file: ../reports/study/pendulum-v0_ddpg_prioritized_return.csv, metric: return, config: {algorithm: ddpg, replay: prioritized}}
    - {label: study, file: ../reports/study/pendulum-v0_ddpg_prioritized_running_mean_100.csv, metric: running_mean_100, config: {algorithm: ddpg, replay: prioritized}}
    - {label: study, file: ../reports/study/pendulum-v0_ddpg_prioritized_test.csv, metric: test_return, config: {algorithm: ddpg, replay: prioritized}}
    - {label: study, file: ../reports/study/pendulum-v0_sac_uniform_return.csv, metric: return, config: {algorithm: sac, replay: uniform}}
    - {label: study, file: ../reports/study/pendulum-v0_sac_uniform_running_mean_100.csv, metric: running_mean_100, config: {algorithm: sac, replay: uniform}}
    - {label: study, file: ../reports/study/pendulum-v0_sac_uniform_test.csv, metric: test_return, config: {algorithm: sac, replay: uniform}}
    - {label: study, file: ../reports/study/pendulum-v0_sac_autotune_uniform_return.csv, metric: return, config: {algorithm: sac_autotune, replay: uniform}}
    - {label: study, file: ../reports/study/pendulum-v0_sac_autotune_uniform_running_mean_100.csv, metric: running_mean_100, config: {algorithm: sac_autotune, replay: uniform}}
    - {label: study, file: ../reports/study/pendulum-v0_sac_autotune_uniform_test.csv, metric: test_return, config: {algorithm: sac_autotune, replay: uniform}}
