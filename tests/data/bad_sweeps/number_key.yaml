name: t
params:
  1: 2
# expect: 3:3: mapping keys must be names, not a number (`1`)
