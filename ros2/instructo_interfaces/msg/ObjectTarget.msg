# Where a demo wants an object (the twin's scene targets): a horizontal position in W.
string name
float64 x  # m
float64 y  # m
