# expect: 1:1: the sweep file is empty; it needs at least `name` and `grid` or `params`
