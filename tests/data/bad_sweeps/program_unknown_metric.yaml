name: x
program:
  command: [sh, -c, "true"]
  metrics: {format: csv, path: m.csv, x: episode, episode_return: r, tests_return: t}
# expect: 4:70: unknown metrics setting `tests_return` (did you mean `test_return`?); valid choices: format, path, test_path, x, x_column, episode_return, episode_steps, test_return, test_std, test_min, test_max, test_steps
