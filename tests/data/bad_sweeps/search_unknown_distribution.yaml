name: x
env: Pendulum-v0
params:
  test: {every_n_episode: 20, n_tests: 2}
search:
  space:
    lr: {loguniform: [1e-4, 1e-3]}
  configurations: 4
  scheduler: {min_episodes: 20, max_episodes: 80, eta: 2}
# expect: 7:10: unknown distribution `loguniform` (did you mean `log_uniform`?); valid choices: uniform, log_uniform, int, choice, set
