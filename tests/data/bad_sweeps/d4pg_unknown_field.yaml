name: x
params:
  algorithm: d4pg
  d4pg:
    nstep: 3
# expect: 5:5: unknown parameter `d4pg.nstep`
