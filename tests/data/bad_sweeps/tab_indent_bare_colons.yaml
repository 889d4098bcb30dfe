	name: t
: : :
# expect: 1:1: a tab in the indentation: YAML indents with spaces only
