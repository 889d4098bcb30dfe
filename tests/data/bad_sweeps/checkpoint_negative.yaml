name: t
params:
  checkpoint.every_n_episodes: -2
# expect: 3:32: `checkpoint.every_n_episodes`: invalid value: integer `-2`, expected a non-negative whole number
