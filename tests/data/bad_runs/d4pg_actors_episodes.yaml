algorithm: d4pg
episodes: 30
test: {every_n_episode: 6}
d4pg:
  actors: 4
# expect: 2:11: episodes (30) must be a multiple of d4pg.actors (4): the actors' episodes end together
# expect: 3:25: test.every_n_episode (6) must be a multiple of d4pg.actors (4): the actors' episodes end together
