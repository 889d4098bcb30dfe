algorithm: d4pg
d4pg:
  v_min: -100
  v_max: 0
  initial_value: 5
# expect: 5:18: d4pg.initial_value (5) must lie on the support, [-100, 0]
