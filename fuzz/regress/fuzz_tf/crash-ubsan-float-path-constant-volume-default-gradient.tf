alpha 0 0
alpha 4095 1
gradient on 1e-4