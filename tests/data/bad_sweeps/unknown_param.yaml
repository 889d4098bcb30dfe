name: x
params:
  batchsize: 30
# expect: 3:3: unknown parameter `batchsize` (did you mean `batch_size`?); valid choices
