name: x
program:
  command: [sh, -c, "true"]
  metrics: {format: parquet, path: m.parquet, x: episode, episode_return: r}
# expect: 4:21: unknown metrics format `parquet`; valid choices: csv, jsonl, tensorboard
