name: x
program:
  command: [sh, -c, "true"]
  metrics: {format: jsonl, path: m.jsonl, x: episode, test_return: eval}
# expect: 4:12: `metrics` needs `episode_return` (the column, key or tag of each training episode's return)
