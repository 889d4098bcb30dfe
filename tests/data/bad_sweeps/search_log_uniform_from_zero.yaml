name: x
env: Pendulum-v0
params:
  test: {every_n_episode: 20, n_tests: 2}
search:
  space:
    lr: {log_uniform: [0, 1e-3], set: [actor_lr, critic_lr]}
  configurations: 4
  scheduler: {min_episodes: 20, max_episodes: 80, eta: 2}
# expect: 7:23: `log_uniform` of `lr` is [low, high] with 0 < low < high
