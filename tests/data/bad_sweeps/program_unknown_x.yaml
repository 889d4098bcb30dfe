name: x
program:
  command: [sh, -c, "true"]
  metrics: {format: csv, path: m.csv, x: step, episode_return: r}
# expect: 4:42: unknown x `step`; valid choices: episode, global_step
