name: x
params:
  episodes: many
# expect: 3:13: `episodes`: invalid type: string "many", expected a non-negative whole number
