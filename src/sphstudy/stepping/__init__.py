"""Time integration: the integrator records and loops, dt rules, complex spectra, dt = accurate."""
