name: x
env: Pendulum-v0
params:
  test: {every_n_episode: 20, n_tests: 2}
search:
  space:
    actor_lr: {log_uniform: [1e-4, 1e-3]}
  sampler: {tpe: {startup: 0, batchsize: 2}}
  configurations: 4
  scheduler: {min_episodes: 20, max_episodes: 80, eta: 2}
# expect: 8:28: `search.sampler.tpe.startup` must be a whole number from 1 to 10000, not 0
# expect: 8:31: unknown key of `tpe` `batchsize`; valid choices: startup, batch, candidates
