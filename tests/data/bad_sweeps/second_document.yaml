name: t
---
name: u
# expect: 2:1: a document marker `---` inside the file
