name: x
env: Pendulum-v0
seeds: 5
params:
  episodes: 100
  test: {every_n_episode: 20, n_tests: 2}
search:
  space:
    soft_target_tau: {uniform: [0.001, 0.01]}
  configurations: 4
  scheduler: {min_episodes: 20, max_episodes: 80, eta: 2}
# expect: 3:8: a search's seeds are `search.tuning_seeds` and `search.final.seeds`; leave `seeds` out
# expect: 5:13: `episodes` is set by the search's scheduler; leave it out
