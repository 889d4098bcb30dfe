# The study's test of its "most important part": SAC-autotune learning Pendulum-v0
# from pictures (64 × 64, 3 stacked RGB frames, action repeat 2) with DrQ's random
# shift and without it, beside the same agent on the state vector. Pixel runs take
# tens of minutes each (≈ 0.1 s an update on one core of these machines), so each
# checkpoints every 5 episodes and the folder gathers complete runs over sessions.
name: pixels-pendulum
description: SAC-autotune from 64 × 64 pictures (3 stacked frames, action repeat 2), with DrQ's random shift and without, beside the same agent on the state, on Pendulum-v0
env: Pendulum-v0
seeds: 10
grid:
  observation: [state, pixels]
  pixels.shift: [4, 0]
exclude:
  - {observation: state, pixels.shift: 0}
params:
  algorithm: sac_autotune
  episodes: 100
  episode_max_len: 200
  random_episodes: 1
  batch_size: 64
  replay_min_size: 500
  replay_max_size: 1e5
  actor_lr: 1e-3
  critic_lr: 1e-3
  alpha_lr: 1e-3
  alpha: 0.1
  soft_target_tau: 0.01
  hidden: [256, 256]
  test: {every_n_episode: 5, n_tests: 10}
  checkpoint: {every_n_episodes: 5}
report:
  final_return: {last_tests: 3}
  notes:
    - >-
      Settings: DrQ's for SAC where Pendulum allows (learning rates 1e-3 for the actor,
      the critics, the encoder and log α; initial α 0.1; critic τ 0.01, encoder τ 0.05;
      batch 64; a replay of 1e5 with updates from 500 transitions), hidden 256×256, one
      update per agent step. Pixel runs see 64 × 64 RGB pictures, 3 stacked (9 channels),
      each action applied twice (100 agent steps and updates an episode, its length and
      return counted in environment steps); their encoder is 3 convolutions of 32 filters
      3 × 3 at strides 2, 2, 1, then linear → LayerNorm → tanh onto 50 features. The state
      runs have the same agent on the 3-value observation (200 agent steps and updates an
      episode).
