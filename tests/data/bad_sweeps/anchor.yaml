name: x
params: &p
  episodes: 3
# expect: 3:11: anchors and aliases are not supported in sweep files
