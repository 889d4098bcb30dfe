name: x
env: Pendulum-v0
params:
  env: Pendulum-v1
# expect: 4:8: `env` is set twice (first at 2:6)
