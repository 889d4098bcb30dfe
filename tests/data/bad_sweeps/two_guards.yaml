name: x
params:
  algorithm: ddpg
  pre_activation_weight: 0.01
  inverted_gradients: true
# expect: 5:23: inverted_gradients leaves no tanh to guard: pre_activation_weight must be 0 with it
