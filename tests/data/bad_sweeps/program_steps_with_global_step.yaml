name: x
program:
  command: [sh, -c, "true"]
  metrics: {format: tensorboard, path: "runs/*", x: global_step, episode_return: r, episode_steps: l}
# expect: 4:85: `episode_steps` is for `x: episode`; with `x: global_step` an episode's length is the difference of consecutive x
