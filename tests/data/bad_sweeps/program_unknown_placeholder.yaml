name: x
grid:
  learning_rate: [1.0e-3, 3.0e-4]
program:
  command: [sh, -c, "echo {learnig_rate}"]
  metrics: {format: csv, path: m.csv, x: episode, episode_return: r}
# expect: 5:21: unknown placeholder (a parameter of the run) `{learnig_rate}` (did you mean `{learning_rate}`?); valid choices: {learning_rate}, {seed}, {rlsweep}
