# replay_min_size is not in the file: the problem is at batch_size, its other field.
batch_size: 3000
# expect: 2:13: replay_min_size (2500) must be at least batch_size (3000)
