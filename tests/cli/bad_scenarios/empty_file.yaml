# error: robots: required key is missing

