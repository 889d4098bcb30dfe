name: x
env: Pendulum-v0
params:
  test: {every_n_episode: 20, n_tests: 2}
search:
  space:
    hidden: {choice: [[64, 64], [256, 256]]}
    discount: {uniform: [0.95, 0.99]}
  configurations: 4
  scheduler: {pbt: {episodes: 80, interval: 20}}
# expect: 10:14: PBT explores what a schedule can set (actor_lr, critic_lr, alpha_lr, soft_target_tau, batch_size, alpha); the space has none of it
# expect: 10:14: a generation ending after 20 episodes holds 1 test phase(s); the objective reads 3
# expect: 10:14: a generation ending after 40 episodes holds 2 test phase(s); the objective reads 3
