mode mip
units fraction
mip-window 0.1 0.9
color 0 1 1 1
