name: x
grid:
  replay: []
# expect: 3:11: grid axis `replay` is empty: give it at least one value
