name: x
program:
  command: [no-such-trainer-xyz, --seed, "{seed}"]
  metrics: {format: csv, path: m.csv, x: episode, episode_return: r}
# expect: 3:13: program `no-such-trainer-xyz` is not found on PATH
