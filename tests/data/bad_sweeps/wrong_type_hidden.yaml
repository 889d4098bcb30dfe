name: x
params:
  hidden: 256
# expect: 3:11: `hidden`: invalid type: integer `256`, expected a sequence
