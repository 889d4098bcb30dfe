name: x
grid:
  algorithm: [ddpg]
overrides:
  - match: {algorithm: ddpg}
# expect: 5:5: an override needs both `match` and `set`
