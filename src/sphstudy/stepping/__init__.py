"""Time integration: the integrator records, their algebra and compiled loops, implicit drivers,
Runge-Kutta for operators that change, dt rules, complex spectra, dt = accurate."""
