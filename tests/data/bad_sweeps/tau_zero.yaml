name: x
params:
  soft_target_tau: 0
# expect: 3:20: soft_target_tau must be in (0, 1] (got 0)
