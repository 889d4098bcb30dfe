name: x
grid:
  algorithm: [ddpg]
overrides:
  - match: {algorithm: sac}
    set: {alpha: 0.3}
# expect: 5:5: this override matches no grid point (check its `match` values)
