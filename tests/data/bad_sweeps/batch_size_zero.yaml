name: x
params:
  batch_size: 0
# expect: 3:15: batch_size must be at least 1 (got 0)
