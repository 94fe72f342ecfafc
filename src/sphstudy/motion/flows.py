"""The motions of moving particles and their periodic box: positions in closed form
(``ShearMotion``: plane Couette flow's rows, each at its own speed along x) or a velocity field whose
positions the integrator carries (``taylor_green``: the cellular flow), and the box's wrap
(``wrap_into``, ``wrapped``) and minimum images (``nearest_image``, ``pair_offset``).

Periods: Lx, and Ly for y (``np.inf``: not periodic, as in the channel). Offsets are minimum images
(``nearest_image``), which need the particles in the box or at most a quarter period outside it; the
neighbour searches and ``heat.FlowHeat`` wrap the positions into it first.
"""
import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..common import jit_cache  # noqa: F401  (first: sets numba's cache folder before any @njit)


@dataclass(frozen=True)
class ShearMotion:
    """Particles moving along x with a velocity fixed per particle, periodic in x on [0, Lx).

    x0, y0: starting positions (every particle, held rows included); u: each particle's x velocity.
    """

    x0: np.ndarray
    y0: np.ndarray
    u: np.ndarray
    Lx: float

    def positions(self, t):
        """(x, y) at time t: x = x0 + u t wrapped into [0, Lx), y = y0 (new arrays)."""
        x = np.empty_like(self.x0)
        _advance(self.x0, self.u, t, self.Lx, x)
        return x, self.y0.copy()

    def x_into(self, t, x):
        """x at time t written into ``x`` (no allocation; y is ``y0``)."""
        _advance(self.x0, self.u, t, self.Lx, x)


@njit(cache=True, inline="always")
def wrapped(v, L):
    """v wrapped into [0, L) (the period L); v itself when it lies there."""
    if 0.0 <= v < L:
        return v
    v = v % L
    return v if v < L else 0.0  # % of a tiny negative number can round to L


@njit(cache=True)
def _advance(x0, u, t, Lx, x):
    for p in range(x0.size):
        x[p] = wrapped(x0[p] + u[p] * t, Lx)
    return x


@njit(cache=True)
def wrap_into(v, L, out):
    """out = v wrapped into [0, L) (no allocation: positions an integrator carried past the box).
    Copied when all lie inside, as they mostly do: in one loop the compiler evaluates the modulo of
    ``wrapped`` for every entry (it vectorises both branches), twenty times the copy's cost."""
    outside = False
    for p in range(v.size):
        out[p] = v[p]
        outside |= (v[p] < 0.0) | (v[p] >= L)
    if outside:
        for p in range(v.size):
            out[p] = wrapped(v[p], L)
    return out


@njit(cache=True)
def taylor_green(x, y, U0, L, u, v):
    """The steady Taylor-Green cellular flow of the periodic box [0, L)^2 into u, v (cm s-1):
    u = U0 sin(kx) cos(ky), v = -U0 cos(kx) sin(ky), k = 2 pi / L, the curl of the stream function
    psi = (U0 / k) sin(kx) sin(ky) (u = dpsi/dy, v = -dpsi/dx); four counter-rotating cells,
    divergence-free. x, y: cm."""
    k = 2.0 * math.pi / L
    for p in range(x.size):
        ax = k * x[p]
        ay = k * y[p]
        sx, cx = math.sin(ax), math.cos(ax)
        sy, cy = math.sin(ay), math.cos(ay)
        u[p] = U0 * sx * cy
        v[p] = -U0 * cx * sy
    return u, v


@njit(cache=True, inline="always")
def nearest_image(d, L):
    """d shifted by the period L towards 0 when |d| > L / 2: the minimum image of an offset
    |d| < 3 L / 2 (of particles in the box, or at most L / 4 outside it). L = inf: d (not periodic)."""
    if d > 0.5 * L:
        d -= L
    elif d < -0.5 * L:
        d += L
    return d


@njit(cache=True, inline="always")
def pair_offset(x, y, i, j, Lx, Ly):
    """x_j - x_i and y_j - y_i, minimum images (periods Lx, Ly >= 2 x the reach; inf: none)."""
    return nearest_image(x[j] - x[i], Lx), nearest_image(y[j] - y[i], Ly)
