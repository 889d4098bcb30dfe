name: x
grid:
  replay: [uniform]
params:
  replay: uniform
# expect: 5:11: `replay` is both a grid axis (line 3) and a parameter
