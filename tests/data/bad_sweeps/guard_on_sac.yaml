name: x
params:
  algorithm: sac
  pre_activation_weight: 0.01
# expect: 4:26: pre_activation_weight guards deterministic actors (ddpg, td3, d4pg); SAC's actor is stochastic
