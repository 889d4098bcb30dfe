name: x
env: Pendulum-v9
# expect: 2:6: `env`: unknown environment `Pendulum-v9`; valid choices
