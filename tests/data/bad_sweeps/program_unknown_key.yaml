name: x
program:
  comand: [sh, -c, "true"]
  metrics: {format: csv, path: m.csv, x: episode, episode_return: r}
# expect: 3:3: unknown program setting `comand` (did you mean `command`?); valid choices: command, inputs, metrics, timeout
# expect: 3:3: `program` needs `command`, e.g. [python, train.py, --seed, "{seed}"]
