name: x
env: Pendulum-v0
params:
  test: {every_n_episode: 20, n_tests: 2}
search:
  space:
    lr: {log_uniform: [1e-4, 1e-3], set: [actor_lr, critic_lrr]}
  configurations: 4
  scheduler: {min_episodes: 20, max_episodes: 80, eta: 2}
# expect: 7:9: unknown parameter `critic_lrr` (did you mean `critic_lr`?); valid choices: actor_lr, algorithm, alpha, alpha_lr, batch_size, 
