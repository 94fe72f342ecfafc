"""The linear stability of the grid schemes under SSP-RK3, shared by the Couette (1-D rows) and
the cellular (2-D) grid tests: the symbol of the linear fifth-order upwind flux, and the largest
CFL number that keeps every mode of a symbol inside SSP-RK3's stability region."""
import numpy as np

UPWIND5 = np.array([2, -13, 47, 27, -3]) / 60  # the linear weights of WENO5's face value, offsets -2..2


def upwind5_symbol(theta):
    """lambda(theta) dx / u of the linear fifth-order upwind flux for speed u = +1, mode e^{i theta x}."""
    face = sum(c * np.exp(1j * k * theta) for k, c in zip(range(-2, 3), UPWIND5))
    return -(1 - np.exp(-1j * theta)) * face


def ssp_rk3_cfl_limit(symbol):
    """Largest nu with |R(nu lambda)| <= 1 for all the symbol, R(z) = 1 + z + z^2/2 + z^3/6 (bisection)."""
    def stable(nu):
        z = nu * symbol
        return np.abs(1 + z + z**2 / 2 + z**3 / 6).max() <= 1 + 1e-12
    lo, hi = 0.0, 4.0
    for _ in range(50):
        lo, hi = ((lo + hi) / 2, hi) if stable((lo + hi) / 2) else (lo, (lo + hi) / 2)
    return lo
