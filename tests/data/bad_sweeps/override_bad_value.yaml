name: x
grid:
  algorithm: [sac]
overrides:
  - match: {algorithm: sac}
    set: {alpha: strong}
# expect: 6:18: `alpha`: invalid type: string "strong", expected f64
