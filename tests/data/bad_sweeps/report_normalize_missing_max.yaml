name: x
report:
  normalize:
    Pendulum-v0: {min: -1600}
# expect: 4:18: `normalize.Pendulum-v0` needs both `min` and `max`
