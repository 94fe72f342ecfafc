"""The convective plate: a rectangle at Ti, edges x = 0 and y = 0 insulated, x = L and y = H
convective to T_inf, -k dT/dn = hc (T - T_inf) (Rook, Yildiz & Dost 2007, Problem 2).

It verifies the wall rules the held plate never exercises: no particle is held, the walls act
only through their images (insulated and Robin), and its exact solution is a product of 1-D series.

(T - T_inf) / (Ti - T_inf) = X(x, t) Y(y, t), each a 1-D Robin series
X(x, t) = sum_n C_n cos(beta_n x / L) exp(-beta_n^2 alpha t / L^2), beta_n tan beta_n = Bi,
Bi = hc L / k, C_n = 4 sin beta_n / (2 beta_n + sin 2 beta_n).
Term count: beta_0 < pi/2, beta_n >= n pi and |C_n| < 1 <= C_0 for n >= 1, so the first omitted
term is below TAIL times the leading one once exp(-(beta_n^2 - beta_0^2) a t) < TAIL.
"""
import numpy as np

from . import analytic
from ..common.parameters import TINY_TEMPERATURE, TINY_WHY, CaseError, Number, declare
from ..sph.particles import convective, insulated
from .base import Rectangle


def robin_roots(biot, count):
    """The first ``count`` positive roots of beta tan beta = Bi (Bi > 0), to round-off.

    Root n lies in (n pi, n pi + pi/2), where it is the only zero of the increasing, pole-free
    g(u) = (n pi + u) sin u - Bi cos u, u = beta - n pi; each is found by Newton's method on u,
    safeguarded by bisection of that bracket, all n at once. Working in u keeps the argument of
    sin and cos in (0, pi/2), so no large-argument reduction spoils the root.
    """
    biot = float(biot)
    if not biot > 0 or not np.isfinite(biot):
        raise ValueError(f"Bi = {biot!r}: the Robin roots need a finite Bi > 0")
    npi = np.pi * np.arange(int(count), dtype=float)
    lo, hi = np.zeros_like(npi), np.full_like(npi, np.pi / 2)
    # arctan(Bi / beta) with beta ~ n pi + pi/4, and ~ sqrt(Bi) for the first root at small Bi.
    u = np.arctan(biot / np.maximum(npi + np.pi / 4, np.sqrt(biot)))
    eps = np.finfo(float).eps
    for _ in range(200):
        s, c = np.sin(u), np.cos(u)
        g = (npi + u) * s - biot * c
        lo = np.where(g < 0, u, lo)
        hi = np.where(g > 0, u, hi)
        new = u - g / ((1.0 + biot) * s + (npi + u) * c)
        new = np.where((new > lo) & (new < hi), new, 0.5 * (lo + hi))
        done = (np.abs(new - u) <= 2.0 * eps * (npi + new)) | (g == 0)
        u = np.where(g == 0, u, new)
        if done.all():
            return npi + u
    raise RuntimeError(f"robin_roots did not converge for Bi = {biot!r}")  # pragma: no cover


def robin_terms_needed(length, alpha, t):
    """Number of Robin terms n = 0, 1, ... whose first omitted term is below round-off of the first.

    Independent of Bi: it bounds beta_n >= n pi and beta_0 < pi / 2.
    """
    m = np.sqrt(-np.log(analytic.TAIL) * length**2 / (alpha * t * np.pi**2) + 0.25)
    return analytic.counted_terms(int(np.floor(m)) + 1, t, f"L = {length!r} cm, alpha = {alpha!r} cm2 s-1",
                                  robin_shortest_time(length, alpha))


def robin_shortest_time(length, alpha):
    """The smallest t (s) at which ``robin_terms_needed`` sums the series within MAX_TERMS terms."""
    return -np.log(analytic.TAIL) * length**2 / (alpha * np.pi**2 * ((analytic.MAX_TERMS - 2.0) ** 2 - 0.25))


def _mode(beta, x, length):
    """The Robin modes cos(beta_n x / L), shape (beta.size, *x.shape)."""
    return np.cos(np.multiply.outer(beta, x / length))


def robin_series(x, length, alpha, t, biot):
    """X(x, L, t) = sum_n C_n cos(beta_n x / L) exp(-beta_n^2 alpha t / L^2), beta_n tan beta_n = Bi.

    The slab [0, L] insulated at x = 0, convective at x = L (Bi = hc L / k), initially 1, ambient 0.
    At t = 0 the initial value 1 is returned, since the series there converges only conditionally.
    """
    x = np.asarray(x, dtype=float)
    analytic.check_time(t)
    if t == 0:
        return np.ones(x.shape)
    beta = robin_roots(biot, robin_terms_needed(length, alpha, t))
    return analytic.modal_sum(
        beta, lambda b: 4.0 * np.sin(b) / (2.0 * b + np.sin(2.0 * b)) * np.exp(-b**2 * alpha * t / length**2),
        lambda b: _mode(b, x, length), x.shape)


def convective_plate_temperature(x, y, t, L, H, alpha, Ti, T_inf, k, hc):
    """Exact T (degree_Celsius) of the convective plate at the points (x, y) (cm) at time t (s).

    k in W cm-1 K-1 and hc in W cm-2 K-1 (any units whose ratio hc / k is in cm-1).
    """
    X = robin_series(x, L, alpha, t, hc * L / k)
    Y = robin_series(y, H, alpha, t, hc * H / k)
    return T_inf + (Ti - T_inf) * X * Y


class ConvectivePlate(Rectangle):
    """Plate at Ti, edges x = 0 and y = 0 insulated, x = L and y = H convective to T_inf: no
    particle is held; the walls act only through the images (without ghosts nothing imposes them,
    and every wall is insulated by the truncated sum)."""

    name = "convective_plate"
    title = "The plate with convective walls"
    # The convective walls' data (the scene bounds the Biot number hc L / k, ``BIOT_RANGE``).
    parameters = {**Rectangle.parameters,
                  "k": declare(1.0, "W cm-1 K-1", "thermal conductivity (convective walls)",
                               Number(1e-6, 1e6, closed_below=True, closed_above=True), follows="Ti"),
                  "hc": declare(0.1, "W cm-2 K-1", "heat transfer coefficient of the convective walls",
                                Number(1e-6, 1e6, closed_below=True, closed_above=True), follows="Ti"),
                  "T_inf": declare(0.0, "degree_Celsius", "ambient temperature of the convective walls",
                                   Number(-1e100, 1e100, closed_below=True, closed_above=True,
                                          smallest=TINY_TEMPERATURE, why_smallest=TINY_WHY),
                                   follows="Ti")}

    # Biot numbers hc L / k (and hc H / k) from 1e-6 to 1e6 span nearly insulated to nearly held
    # walls; beyond, the Robin roots sit within round-off of those limits' roots.
    BIOT_RANGE = (1e-6, 1e6)

    def check(self, case):
        super().check(case)
        for length in ("L", "H"):
            biot = case.hc * getattr(case, length) / case.k
            if not self.BIOT_RANGE[0] <= biot <= self.BIOT_RANGE[1]:
                raise CaseError(f"<<hc>> = {case.hc!r} W cm-2 K-1: the Biot number hc {length} / k = "
                                f"{biot:.3g} is outside [{self.BIOT_RANGE[0]:g}, {self.BIOT_RANGE[1]:g}]")

    def walls(self, case):
        robin = convective(case.k, case.hc, case.T_inf)
        return [insulated(), robin, insulated(), robin]

    def held_temperature(self, case):
        return case.T_inf  # no particle is held; the band's other end

    def exact(self, case, x, y, t):
        return convective_plate_temperature(x, y, t, case.L, case.H, case.alpha, case.Ti, case.T_inf,
                                            case.k, case.hc)

    def _first_roots(self, case):
        return (robin_roots(case.hc * case.L / case.k, 1)[0], robin_roots(case.hc * case.H / case.k, 1)[0])

    def slowest_rate(self, case):
        """The series' first term's decay rate (s^-1), along x and y."""
        bx, by = self._first_roots(case)
        return -case.alpha * ((bx / case.L) ** 2 + (by / case.H) ** 2)

    def envelope(self, case, x, y):
        """The series' first term: the continuum's slowest mode at the points."""
        bx, by = self._first_roots(case)
        return _mode(bx, x, case.L) * _mode(by, y, case.H)

    def shortest_time(self, case):
        return robin_shortest_time(max(case.L, case.H), case.alpha)
