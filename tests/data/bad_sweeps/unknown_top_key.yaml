name: x
envs: Pendulum-v0
# expect: 2:1: unknown top-level key `envs` (did you mean `env`?); valid choices
