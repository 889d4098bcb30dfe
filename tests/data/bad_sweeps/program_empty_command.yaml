name: x
program:
  command: []
  metrics: {format: csv, path: m.csv, x: episode, episode_return: r}
# expect: 3:12: `command` is empty: give at least the program to run
