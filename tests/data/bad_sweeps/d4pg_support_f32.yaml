name: x
params:
  algorithm: d4pg
  d4pg: {v_min: 1e8, v_max: 100000001}
# expect: 4:17: d4pg.v_min (100000000) and d4pg.v_max (100000001) with 51 atoms are too close for float32, the support's precision (its atoms would coincide): widen the interval, or use fewer atoms
