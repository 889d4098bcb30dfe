name: t
params:
  checkpoint: {every: 3}
# expect: 3:16: unknown parameter `checkpoint.every`; valid choices: actor_lr
