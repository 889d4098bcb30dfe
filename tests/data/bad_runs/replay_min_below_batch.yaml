env: Pendulum-v0
batch_size: 64
replay_min_size: 32
# expect: 3:18: replay_min_size (32) must be at least batch_size (64)
