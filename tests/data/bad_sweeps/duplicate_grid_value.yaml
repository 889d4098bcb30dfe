name: x
grid:
  actor_lr: [1e-4, 0.0001]
# expect: 3:20: duplicate value 0.0001 in grid axis `actor_lr`
