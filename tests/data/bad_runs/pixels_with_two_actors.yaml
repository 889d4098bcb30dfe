algorithm: d4pg
episodes: 30
observation: pixels
d4pg: {actors: 2, v_min: -1500, v_max: 0}
# expect: 4:16: a pixel run has one actor: its pictures are stored as one stream (got d4pg.actors: 2)
