name: x
params:
  discount: -0.5
# expect: 3:13: discount must be in [0, 1] (got -0.5)
