name: x
grid:
  replay: uniform
# expect: 3:11: grid axis `replay` must be a list of values, not a string
