alpha 2 0
alpha 1 1
