name: ../escape
# expect: 1:7: `name` must be a plain name (letters, digits, `_`, `-`, `.`): it names the folder reports/<name>/
