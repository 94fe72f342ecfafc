"""A case's method: the operators f = A T + b, smoothing lengths, stability limits, the spectral solution."""
