name: x
grid:
  algorithm: [ddpg, sac]
report:
  references:
    - {label: study, file: ../references/good.csv, metric: test_returns, config: {algorithm: ddpg}, runs: 10}
# expect: 6:60: unknown reference metric `test_returns` (did you mean `test_return`?); valid choices: return, running_mean_100, test_return
