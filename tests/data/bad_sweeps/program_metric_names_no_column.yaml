name: x
program:
  command: [sh, -c, "true"]
  metrics:
    format: csv
    path: m.csv
    x: episode
    episode_return: r
    test_return:
# expect: 9:5: `metrics.test_return` must name the column, key or tag it is read from, not empty
