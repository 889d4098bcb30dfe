name: x
params:
  test: {n_test: 5}
# expect: 3:10: unknown parameter `test.n_test` (did you mean `test.n_tests`?); valid choices
