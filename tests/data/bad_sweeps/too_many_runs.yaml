name: x
seeds: 100000
grid:
  actor_lr: [1e-4, 2e-4, 3e-4]
# expect: 4:13: the grid expands to 3 points × 100000 seeds; at most 10000 points and 100000 runs
