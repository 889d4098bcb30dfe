name: x
params:
  discount: 1.01
# expect: 3:13: discount must be in [0, 1] (got 1.01)
