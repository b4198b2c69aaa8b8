mode mip
mip-window 0 1e-40
