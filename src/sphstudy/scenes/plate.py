"""The plate: a rectangle at Ti with all four edges held at Tb (Rook et al. 2007, Problem 1; the
paper's benchmark).

It verifies the solver because its exact solution is a converged series, it has the steepest
gradients at the walls (testing the boundary treatment) and its smooth centre tests the kernel.

T = Tb + (Ti - Tb) P(x, L, t) P(y, H, t), where P is the 1-D odd-sine series
P(x, L, t) = (4 / pi) sum_{k odd} exp(-alpha pi^2 k^2 t / L^2) sin(k pi x / L) / k.
"""
import numpy as np

from . import analytic
from ..common.parameters import TINY_TEMPERATURE, TINY_WHY, Number, declare
from ..sph.particles import dirichlet
from .base import Rectangle


def _rate(k, length, alpha):
    """Decay rate (s^-1) of the odd-sine mode k on [0, L]."""
    return alpha * np.pi**2 * k**2 / length**2


def _mode(k, x, length):
    """The odd-sine modes sin(k pi x / L), shape (k.size, *x.shape)."""
    return np.sin(np.multiply.outer(k, np.pi * x / length))


def terms_needed(length, alpha, t):
    """Number of odd terms k = 1, 3, ... whose tail exp(-a k^2 t) / k is below round-off."""
    # Smallest odd k with exp(-a k^2 t) / k < TAIL; exp(-a k^2 t) < TAIL suffices.
    k = np.sqrt(-np.log(analytic.TAIL) / (_rate(1.0, length, alpha) * t))
    count = int(np.ceil((k + 1.0) / 2.0)) + 1
    return analytic.counted_terms(count, t, f"L = {length!r} cm, alpha = {alpha!r} cm2 s-1",
                                  shortest_time(length, alpha))


def shortest_time(length, alpha):
    """The smallest t (s) at which ``terms_needed`` sums the series within MAX_TERMS terms."""
    return -np.log(analytic.TAIL) / (_rate(1.0, length, alpha) * (2.0 * analytic.MAX_TERMS - 3.0) ** 2)


def odd_sine_series(x, length, alpha, t):
    """P(x, L, t) = (4/pi) sum_{k odd} exp(-alpha pi^2 k^2 t / L^2) sin(k pi x / L) / k.

    P -> 1 inside (0, L) as t -> 0 and is 0 at x = 0 and x = L. At t = 0 the initial value
    (1 inside, 0 on the edges) is returned, since the series there is only conditionally convergent.
    """
    x = np.asarray(x, dtype=float)
    analytic.check_time(t)
    if t == 0:
        return np.where((x > 0) & (x < length), 1.0, 0.0)
    k = 2.0 * np.arange(terms_needed(length, alpha, t)) + 1.0
    result = analytic.modal_sum(k, lambda kk: np.exp(-alpha * np.pi**2 * kk**2 * t / length**2) / kk,
                                lambda kk: _mode(kk, x, length), x.shape)
    return 4.0 / np.pi * result


def plate_temperature(x, y, t, L, H, alpha, Ti, Tb):
    """Exact T (degree_Celsius) at the points (x, y) (cm, arrays of one shape) at time t (s)."""
    return Tb + (Ti - Tb) * odd_sine_series(x, L, alpha, t) * odd_sine_series(y, H, alpha, t)


class Plate(Rectangle):
    """Square (or rectangular) plate at Ti with all four edges held at Tb."""

    name = "plate"
    title = "The plate of the paper"
    # |Tb| up to 1e100 and a nonzero one from 1e-100 on, like Ti's (``TINY_TEMPERATURE``).
    parameters = {**Rectangle.parameters,
                  "Tb": declare(0.0, "degree_Celsius", "wall temperature",
                                Number(-1e100, 1e100, closed_below=True, closed_above=True,
                                       smallest=TINY_TEMPERATURE, why_smallest=TINY_WHY),
                                follows="Ti")}
    paper = True

    def walls(self, case):
        return [dirichlet(case.Tb)] * 4

    def held_temperature(self, case):
        return case.Tb

    def exact(self, case, x, y, t):
        """Analytical T at the points (x, y) at time t (s)."""
        return plate_temperature(x, y, t, case.L, case.H, case.alpha, case.Ti, case.Tb)

    def slowest_rate(self, case):
        """The continuum's slowest eigenvalue (s^-1): the series' first term, k = 1 along x and y,
        alpha pi^2 (1 / L^2 + 1 / H^2)."""
        # Written out, not as _rate(1, L) + _rate(1, H): that sum rounds differently, and the
        # lambda_slowest_exact of every plate case file would change in its last bits.
        return -case.alpha * np.pi**2 * (1 / case.L**2 + 1 / case.H**2)

    def envelope(self, case, x, y):
        """The continuum's slowest mode at the points."""
        return _mode(1.0, x, case.L) * _mode(1.0, y, case.H)

    def shortest_time(self, case):
        return shortest_time(max(case.L, case.H), case.alpha)
