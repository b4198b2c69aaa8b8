alpha 0.1 0
alpha 0.1000001 1
