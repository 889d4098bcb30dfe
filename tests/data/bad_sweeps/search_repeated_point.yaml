name: x
env: Pendulum-v0
params:
  test: {every_n_episode: 20, n_tests: 2}
search:
  space:
    hidden: {choice: [[64], [128]]}
  configurations: 3
  scheduler: {max_episodes: 40}
# expect: 6:3: configurations #1 and #2 are the same point (a space of choices alone has few points): ask for fewer configurations or add a 
