name: x
grid:
  algorithm: [ddpg, sac]
exclude: {algorithm: sac}
# expect: 4:10: `exclude` must be a list of {field: value or [values], ...}
