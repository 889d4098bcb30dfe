name: x
program:
  command: [python3, train.py]
  inputs: [train.py]
  metrics: {format: csv, path: m.csv, x: episode, episode_return: r}
# expect: 4:12: cannot read input `train.py`: No such file or directory (os error 2)
