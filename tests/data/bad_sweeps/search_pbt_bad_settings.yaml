name: x
env: Pendulum-v0
params:
  test: {every_n_episode: 20, n_tests: 2}
search:
  space:
    actor_lr: {log_uniform: [1e-4, 1e-3]}
  configurations: 4
  scheduler: {pbt: {episodes: 100, interval: 30, quantile: 0.7, perturb: [], exploit: top}}
# expect: 9:20: `pbt.episodes` (100) must be a multiple of `interval` (30), two generations at least
# expect: 9:60: `search.scheduler.pbt.quantile` must be a number in (0, 0.5]
# expect: 9:74: `search.scheduler.pbt.perturb` must be a list of factors > 0, as [0.8, 1.2]
# expect: 9:78: unknown key of `pbt` `exploit`; valid choices: episodes, interval, quantile, resample, perturb
