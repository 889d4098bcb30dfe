name: x
program:
  command: [sh, -c, "true"]
  metrics:
    format: csv
    path: "../../../**/*.txt"
    test_path: /tmp/tests.csv
    x: episode
    episode_return: r
# expect: 6:11: `metrics.path` `../../../**/*.txt` must be a glob inside the run's working folder (no absolute path, no `..`)
# expect: 7:16: `metrics.test_path` `/tmp/tests.csv` must be a glob inside the run's working folder (no absolute path, no `..`)
