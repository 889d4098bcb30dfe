name: x
grid:
  algorithm: [ddpg, sac]
report:
  references:
    - {label: study, file: ../references/missing.csv, metric: test_return, config: {algorithm: ddpg}, runs: 10}
# expect: 6:28: bad reference file: cannot read ../references/missing.csv: No such file or directory
