env: Pendulum-v0
seeds: 2
# expect: 1:1: the sweep has no `name` (it names the output folder reports/<name>/)
