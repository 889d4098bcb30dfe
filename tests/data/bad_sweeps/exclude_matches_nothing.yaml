name: x
grid:
  algorithm: [ddpg, sac]
exclude:
  - {algorithm: td3}
# expect: 5:5: this exclude matches no grid point (check its values)
