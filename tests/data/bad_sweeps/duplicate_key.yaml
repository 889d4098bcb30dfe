name: x
seeds: 2
seeds: 3
# expect: 3:1: duplicate key `seeds`
