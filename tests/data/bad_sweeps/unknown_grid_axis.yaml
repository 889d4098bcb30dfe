name: x
grid:
  algo: [ddpg]
# expect: 3:3: unknown parameter `algo`; valid choices
