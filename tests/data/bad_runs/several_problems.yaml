env: MountainCarContinuous-v0
discount: 1.5
soft_target_tau: 0
hidden: [64, 0]
# expect: 2:11: discount must be in [0, 1] (got 1.5)
# expect: 3:18: soft_target_tau must be in (0, 1] (got 0)
# expect: 4:9: hidden widths must be at least 1 (got [64, 0])
