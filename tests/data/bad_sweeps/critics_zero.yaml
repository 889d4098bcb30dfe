name: x
params:
  critics: 0
# expect: 3:12: critics must be at least 1
