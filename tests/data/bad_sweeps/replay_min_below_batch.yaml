name: x
params:
  batch_size: 64
  replay_min_size: 32
# expect: 4:20: replay_min_size (32) must be at least batch_size (64)
