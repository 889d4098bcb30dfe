name: x
env: Pendulum-v0
params:
  test: {every_n_episode: 20, n_tests: 2}
search:
  space:
    soft_target_tau: {uniform: [0.001, 0.01]}
  configurations: 3
  scheduler: {max_episodes: 40}
  objective: area
  final: {top: 4}
# expect: 6:3: `final.top` is 4 but the search has 3 configurations
