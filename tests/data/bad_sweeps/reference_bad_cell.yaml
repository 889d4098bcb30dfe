name: x
grid:
  algorithm: [ddpg, sac]
report:
  references:
    - {label: study, file: ../references/bad_cell.csv, metric: test_return, config: {algorithm: ddpg}, runs: 10}
# expect: 6:28: bad reference file: ../references/bad_cell.csv:3:2: `abc` is not a finite number (mean)
