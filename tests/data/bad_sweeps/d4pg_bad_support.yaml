name: x
params:
  algorithm: d4pg
  d4pg: {v_min: 10, v_max: -10}
# expect: 4:17: d4pg.v_min (10) must be below d4pg.v_max (-10), both finite
