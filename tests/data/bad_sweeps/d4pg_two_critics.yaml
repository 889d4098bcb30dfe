name: x
grid:
  algorithm: [ddpg, d4pg]
params:
  critics: 2
# expect: 5:12: D4PG has one distributional critic (got critics: 2)
