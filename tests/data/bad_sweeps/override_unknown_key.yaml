name: x
grid:
  algorithm: [ddpg]
overrides:
  - match: {algorithm: ddpg}
    sett: {alpha: 0.3}
# expect: 6:5: unknown override key `sett` (did you mean `set`?); valid choices
