# phantom: the Shepp-Logan phantom of dctvol-phantom-raw (skull at 1,
# brain 0.2, ellipsoid 5 and the small tumours 0.3, ventricles 0)
units fraction
alpha 0.24 0
alpha 0.28 0.8
alpha 0.34 0.8
alpha 0.38 0
alpha 0.85 0
alpha 0.95 0.06
color 0.24 1.00 0.55 0.20
color 0.38 1.00 0.75 0.30
color 0.85 0.70 0.82 1.00
gradient on 0.04
shading on
ambient 0.3
diffuse 0.7
specular 0.3
shininess 24
