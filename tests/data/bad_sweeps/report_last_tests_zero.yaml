name: x
report:
  final_return: {last_tests: 0}
# expect: 3:30: `last_tests` must be a whole number ≥ 1 (test phases averaged per run)
