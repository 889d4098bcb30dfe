name: x
params:
  replay: per
# expect: 3:11: `replay`: unknown variant `per`, expected `uniform` or `prioritized`
