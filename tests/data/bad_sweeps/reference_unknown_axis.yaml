name: x
grid:
  algorithm: [ddpg, sac]
report:
  references:
    - {label: study, file: ../references/good.csv, metric: test_return, config: {replay: uniform}, runs: 10}
# expect: 6:81: unknown grid axis `replay`; valid choices: algorithm
