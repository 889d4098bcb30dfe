- name: x
# expect: 1:1: a sweep file is a mapping of name, description, env, seeds, grid, exclude, params, overrides, report, program, search, not a list
