name: x
report:
  notes:
    - The first paragraph is text.
    - beta: 0.76
# expect: 5:7: a note must be a paragraph of text, not a mapping
