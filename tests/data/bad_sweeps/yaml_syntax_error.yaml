name: x
grid:
  replay: [uniform, prioritized
# expect: 5:1: YAML syntax error: while parsing a flow sequence, expected ',' or ']'
