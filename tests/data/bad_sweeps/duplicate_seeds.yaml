name: x
seeds: [0, 1, 1]
# expect: 2:15: duplicate seed 1
