name: x
params:
  algorithm: d4pg
  d4pg: {exploration: normal}
# expect: 4:23: `d4pg.exploration`: unknown variant `normal`, expected `gaussian` or `ou`
