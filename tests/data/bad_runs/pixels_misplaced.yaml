algorithm: sac
pixels:
  size: 32
# expect: 3:3: the pixels settings are a pixel run's (observation: pixels); on a state run they would change the run id and nothing else
