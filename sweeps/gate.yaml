# The regression gate of `cargo xtask test`: all five algorithms × both replay
# buffers on short Pendulum-v0 runs, with raised learning rates so that they
# learn within 8,000 steps (from ≈ −1300 at the first test phase to ≈ −150),
# and enough seeds that the check sees a drop of 15% of that: with 40 seeds
# the minimum detectable drop (α 0.01, power 0.9) is a few percent of each
# configuration's learning span, at most 12% (TD3 with uniform replay, the
# slowest learner here, whose seeds that never swing up make it the widest; at
# 24 seeds it was 19%). Shorter runs leave more seeds mid-swing-up and cost power.
#
# D4PG's rows use a support that spans Pendulum's returns, 21 atoms (a third of
# the cost of the paper's 51 here), the paper's 5-step returns and the
# saturation guard (pre_activation_weight 1e-2). Without the guard a third to a
# half of the 5-step seeds end below -400 in 40 episodes (20 seeds a replay:
# σ 435-471, 8-10 seeds stuck; the drop the check could detect several times
# 15% of the spans); with the guard, which keeps the actor's pre-tanh outputs
# off tanh's flat ends, none of 40 (σ 32-39). 1-step returns learnt without it.
# ≈ 4 minutes on 2 cores (3 min 42 s on an Ice Lake Xeon at 2.6 GHz).
name: gate
description: Regression gate — DDPG, TD3, SAC, SAC-autotune, D4PG × uniform, prioritized replay, 40 seeds of 40 Pendulum-v0 episodes
env: Pendulum-v0
seeds: 40
grid:
  algorithm: [ddpg, td3, sac, sac_autotune, d4pg]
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
overrides:
  - match: {algorithm: [d4pg]}
    set: {actor_lr: 1e-3, pre_activation_weight: 1e-2, d4pg: {v_min: -1500, v_max: 0, atoms: 21, n_step: 5}}
