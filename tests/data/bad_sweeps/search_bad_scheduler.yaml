name: x
env: Pendulum-v0
params:
  test: {every_n_episode: 20, n_tests: 2}
search:
  space:
    soft_target_tau: {uniform: [0.001, 0.01]}
    gamma: {uniform: [0.9, 1.5], set: discount}
  configurations: 4
  scheduler: {min_episodes: 100, max_episodes: 80, eta: 1}
# expect: 8:12: `discount` cannot take 1.5: discount must be in [0, 1] (got 1.5)
# expect: 10:15: `min_episodes` (100) is above `max_episodes` (80)
# expect: 10:57: `scheduler.eta` must be a whole number from 2 to 1000, not 1
