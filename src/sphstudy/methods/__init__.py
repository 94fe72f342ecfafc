"""A case's method: the methods' records and their operators f = A T + b, smoothing lengths,
stability limits, the spectral solution and its rules."""
