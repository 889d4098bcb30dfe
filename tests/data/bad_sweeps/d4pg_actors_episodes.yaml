name: x
params:
  algorithm: d4pg
  episodes: 30
  test: {every_n_episode: 8}
  d4pg: {actors: 4}
# expect: 4:13: episodes (30) must be a multiple of d4pg.actors (4): the actors' episodes end together
