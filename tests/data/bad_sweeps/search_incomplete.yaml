name: x
env: Pendulum-v0
params:
  test: {every_n_episode: 20, n_tests: 2}
search:
  space: {}
  tuning_seeds: 0
# expect: 6:3: the search has no `configurations` (how many points it samples)
# expect: 6:3: the search has no `scheduler` (`max_episodes` at least)
# expect: 6:10: `search.space` is empty: give it at least one parameter
# expect: 7:17: `search.tuning_seeds` must be a whole number from 1 to 1000, not 0
