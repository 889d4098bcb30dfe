name: x
grid:
  soft_target_tau: [0.005, 1.5]
# expect: 3:28: soft_target_tau must be in (0, 1] (got 1.5) (grid point soft_target_tau=1.5)
