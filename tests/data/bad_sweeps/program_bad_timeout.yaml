name: x
program:
  command: [sh, -c, "true"]
  metrics: {format: csv, path: m.csv, x: episode, episode_return: r}
  timeout: two hours
# expect: 5:12: `timeout` must be a duration such as 90s, 30m or 2h (or seconds), not `two hours`
