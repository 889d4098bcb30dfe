name: t
: 3
# expect: 2:1: a key is missing (an empty or null key, e.g. a line starting with `:`)
