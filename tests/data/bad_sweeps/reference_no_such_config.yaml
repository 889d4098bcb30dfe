name: x
grid:
  algorithm: [ddpg, sac]
report:
  references:
    - {label: study, file: ../references/good.csv, metric: test_return, config: {algorithm: td3}, runs: 10}
# expect: 6:81: reference `study`: no configuration of the grid is algorithm=td3
