name: x
params:
  seed: 3
# expect: 3:3: `seed` is set by the top-level `seeds` (a count or a list)
