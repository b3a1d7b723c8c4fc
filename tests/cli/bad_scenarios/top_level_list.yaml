# error: expected a mapping at the top level, got list
- a
- b
