name: x
params:
  batch_size: 2.5
# expect: 3:15: `batch_size`: invalid value: floating point `2.5`, expected a non-negative whole number
