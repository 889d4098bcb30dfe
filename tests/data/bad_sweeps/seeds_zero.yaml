name: x
seeds: 0
# expect: 2:8: `seeds` must be a count from 1 to 100000 or a list of seeds, not 0
