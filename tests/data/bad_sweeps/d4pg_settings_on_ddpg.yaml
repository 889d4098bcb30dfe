name: x
params:
  algorithm: ddpg
  d4pg: {exploration: ou}
# expect: 4:23: the d4pg settings are D4PG's (algorithm: d4pg); on a ddpg run they would change the run id and nothing else
