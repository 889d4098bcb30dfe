name: x
program:
  command: [sh, -c, "echo {seed"]
  metrics: {format: csv, path: m.csv, x: episode, episode_return: r}
# expect: 3:21: unclosed `{` in `echo {seed` (write `{{` for a literal brace)
