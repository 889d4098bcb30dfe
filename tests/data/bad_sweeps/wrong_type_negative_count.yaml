name: x
params:
  episodes: -3
# expect: 3:13: `episodes`: invalid value: integer `-3`, expected a non-negative whole number
