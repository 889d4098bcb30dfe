name: x
report:
  normalize:
    Pendulum-v9: {min: -1600, max: -150}
# expect: 4:5: unknown environment `Pendulum-v9`
