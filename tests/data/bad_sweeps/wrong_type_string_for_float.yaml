name: x
params:
  discount: high
# expect: 3:13: `discount`: invalid type: string "high", expected f64
