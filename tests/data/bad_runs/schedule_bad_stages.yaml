algorithm: sac_autotune
episodes: 10
schedule:
  - {after: 4, alpha: 0.1}
  - {after: 3, actor_lr: -1}
  - {after: 12}
# expect: 4:5: schedule stage 1: alpha is the temperature of sac (fixed α): sac_autotune learns its α, the other algorithms have none
# expect: 5:5: schedule stage 2: `after` (3) must be above the previous stage's (4) and below episodes (10)
# expect: 5:5: schedule stage 2: actor_lr must be a finite number ≥ 0 (got -1)
# expect: 6:5: schedule stage 3: `after` (12) must be above the previous stage's (4) and below episodes (10)
# expect: 6:5: schedule stage 3: sets nothing (a stage can set actor_lr, critic_lr, alpha_lr, soft_target_tau, batch_size, alpha)
