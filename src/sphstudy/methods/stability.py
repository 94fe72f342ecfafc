"""Stability limits of the explicit integrators from the spectrum of the assembled operator.

Brookshaw's interior block is symmetric negative definite (uniform volumes, radial kernel), so
its eigenvalues are real and negative; an explicit scheme with real-axis stability interval
[-c, 0] is stable for dt <= c / |lambda|max. A non-symmetric operator (the consistent Laplacian)
has a complex spectrum: its limits come from ``nonsymmetric``. The Monaghan-Cleary estimate
0.15 h^2 / alpha (at the smallest h, where h varies) is reported beside them for comparison.
Eigenvalues in s^-1, limits in s.
"""
import math

import numpy as np
import scipy.linalg

from ..stepping import nonsymmetric
from ..stepping.integrators import INTEGRATORS
from ..scenes import SCENES

# Below this many unknowns a dense eigensolver is quicker and always converges.
_DENSE_BELOW = 600


def monaghan_cleary_limit(h, alpha):
    """dt <= 0.15 h^2 / alpha (Monaghan & Cleary), s."""
    return 0.15 * h * h / alpha


def plane_wave_guess(A, x, y, dx, envelope, grid=12):
    """The plane wave cos(kx x) cos(ky y) (times the envelope) of lowest Rayleigh quotient on a grid
    of wave numbers up to pi / dx: a start close to the fastest mode, for any particle layout."""
    best, best_q = None, np.inf
    for kx in np.linspace(0.0, np.pi / dx, grid + 1):
        cx = np.cos(kx * x) * envelope
        for ky in np.linspace(0.0, np.pi / dx, grid + 1):
            v = cx * np.cos(ky * y)
            q = v @ (A @ v) / (v @ v)
            if q < best_q:
                best, best_q = v, q
    return best


def lanczos_extreme(A, v0, end, max_steps=200, rtol=1e-12):
    """Extreme Ritz value (end = 'lowest' or 'highest') of symmetric A from Lanczos with full
    reorthogonalisation started at v0, stopped once it changes by less than rtol over 10 steps.

    A Ritz value converges to the eigenvalue much faster than ARPACK's residual test admits when
    the spectrum's edge is clustered (as on a lattice); it never lies outside the spectrum.
    """
    n = A.shape[0]
    steps = min(max_steps, n)
    basis = np.empty((steps, n))
    diagonal, off_diagonal = [], []
    q = v0 / np.linalg.norm(v0)
    pick = (lambda values: values[0]) if end == "lowest" else (lambda values: values[-1])
    previous = None
    for j in range(steps):
        basis[j] = q
        w = A @ q
        diagonal.append(q @ w)
        w -= basis[: j + 1].T @ (basis[: j + 1] @ w)
        w -= basis[: j + 1].T @ (basis[: j + 1] @ w)  # twice is enough (Kahan)
        beta = np.linalg.norm(w)
        if (j + 1) % 10 == 0 or beta <= 1e-14 * abs(diagonal[-1]) or j + 1 == steps:
            ritz = pick(scipy.linalg.eigvalsh_tridiagonal(np.array(diagonal), np.array(off_diagonal)))
            if beta <= 1e-14 * abs(diagonal[-1]) or (previous is not None
                                                    and abs(ritz - previous) <= rtol * abs(ritz)):
                return float(ritz)
            previous = ritz
        off_diagonal.append(beta)
        q = w / beta
    return float(ritz)


def extreme_eigenvalues(A, x, y, dx, envelope):
    """(lambda_fastest, lambda_slowest) of the symmetric operator A on particles at (x, y): its most
    negative eigenvalue, and the one closest to 0 (s^-1); ``envelope``: the continuum's slowest mode
    at the particles (``Scene.envelope``), the start of the search."""
    if A.shape[0] < _DENSE_BELOW:
        values = scipy.linalg.eigvalsh(A.toarray())
        return float(values[0]), float(values[-1])
    fastest = lanczos_extreme(A, plane_wave_guess(A, x, y, dx, envelope), "lowest")
    slowest = lanczos_extreme(A, envelope, "highest")
    return fastest, slowest


def dt_limit(integrator, lambda_max):
    """Largest stable dt (s) of ``integrator`` for spectral radius lambda_max (s^-1): its stability
    interval (``integrators.Integrator.interval``) over lambda_max; inf if implicit."""
    return INTEGRATORS[integrator].interval / lambda_max


def analyse(op, lat, case):
    """Stability attributes of one case (names as stored in its netCDF file)."""
    inner = lat.interior
    x, y = lat.x[inner], lat.y[inner]
    explicit = [name for name, record in INTEGRATORS.items() if not record.implicit]
    A = op.A
    scene = SCENES[case.scene]
    envelope = scene.envelope(case, x, y)
    if op.symmetric:
        fastest, slowest = extreme_eigenvalues(A, x, y, lat.dx, envelope)
        lambda_max = abs(fastest)
        limits = {f"dt_limit_{name}": dt_limit(name, lambda_max) for name in explicit}
    else:  # a complex spectrum: every dt lambda inside each scheme's region (nonsymmetric.py)
        values, slowest = nonsymmetric.extreme_eigenvalues(
            A, plane_wave_guess(A, x, y, lat.dx, envelope))
        lambda_max = float(np.abs(values).max())
        limits = {f"dt_limit_{name}": nonsymmetric.dt_limit(name, values) for name in explicit}
    return {
        "lambda_max": lambda_max,
        "lambda_slowest": slowest,
        "lambda_slowest_exact": scene.slowest_rate(case),
        "dt_limit": limits.get(f"dt_limit_{case.integrator}", math.inf),
        **limits,
        "dt_limit_monaghan_cleary": monaghan_cleary_limit(case.h_range[0], case.alpha),
    }
