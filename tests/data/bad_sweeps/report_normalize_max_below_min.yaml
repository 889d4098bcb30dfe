name: x
report:
  normalize:
    Pendulum-v0: {min: -150, max: -1600}
# expect: 4:18: `normalize.Pendulum-v0`: `max` must be above `min`
