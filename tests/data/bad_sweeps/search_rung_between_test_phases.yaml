name: x
env: Pendulum-v0
params:
  test: {every_n_episode: 20, n_tests: 2}
search:
  space:
    soft_target_tau: {uniform: [0.001, 0.01]}
  configurations: 4
  objective: {last_tests: 2}
  scheduler: {min_episodes: 25, max_episodes: 100, eta: 2}
# expect: 10:14: a rung of 25 episodes does not end on a test phase (test.every_n_episode is 20)
# expect: 10:14: a rung of 50 episodes does not end on a test phase (test.every_n_episode is 20)
