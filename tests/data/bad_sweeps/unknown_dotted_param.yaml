name: x
params:
  ou.sigmaa: 0.2
# expect: 3:3: unknown parameter `ou.sigmaa` (did you mean `ou.sigma`?); valid choices
