name: x
report:
  final_returns: {last_tests: 3}
# expect: 3:3: unknown report setting `final_returns` (did you mean `final_return`?); valid choices
