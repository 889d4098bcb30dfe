name: x
params:
  batch_size: 0
  discount: 2
  episodez: 3
# expect: 3:15: batch_size must be at least 1 (got 0)
# expect: 4:13: discount must be in [0, 1] (got 2)
# expect: 5:3: unknown parameter `episodez` (did you mean `episodes`?)
