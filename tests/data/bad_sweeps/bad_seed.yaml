name: x
seeds: [0, -1]
# expect: 2:12: a seed is a whole number ≥ 0, not -1
