"""Stability limits of the explicit integrators for a non-symmetric operator (complex spectrum).

The consistent Laplacian's A is not symmetric: its eigenvalues lambda may be complex (in
conjugate pairs). Each explicit scheme applied to du/dt = lambda u multiplies u (or its state) by
an amplification of spectral radius rho(z), z = dt lambda (its record's ``amplification``,
``integrators``); it is stable iff rho(dt lambda) <= 1 for every eigenvalue. ``dt_limit`` is the
largest dt with that, found along each eigenvalue's ray z = s lambda / |lambda| (first exit from
the region, bisected to round-off); on the negative real axis it reproduces the symmetric limits
c / |lambda| (c: the record's ``interval``, derived from the same amplification).

Below _DENSE_BELOW unknowns every eigenvalue is used (exact). Above, the limit is taken over the
_FAST_COUNT Ritz values of largest modulus (Arnoldi): exact if the binding eigenvalue is among them,
which holds when the spectrum hugs the negative real axis (measured |Im/Re| <= 0.05, so an
eigenvalue of smaller modulus would need a larger angle to bind; docs/consistent.md checks this
against the dense answer). Eigenvalues in s^-1, limits in s.
"""
import numpy as np
import scipy.linalg

from .integrators import INTEGRATORS

# Below this many unknowns the dense eigenvalues are quicker and always complete.
_DENSE_BELOW = 600
# Eigenvalues of largest modulus ARPACK finds for the limits of a large operator.
_FAST_COUNT = 12


def ray_limits(integrator, eigenvalues, reach=4.0, samples=4000, bisections=60):
    """For each eigenvalue, the largest dt (s) with rho(s lambda) <= 1 for every 0 <= s <= dt (0 if
    it grows from the start): the ray sampled geometrically in |z| in (0, reach], the first sample
    outside the region bisected against the last inside. Every region here lies within |z| < 4."""
    lam = np.asarray(eigenvalues, complex)
    rho = INTEGRATORS[integrator].amplification.radius
    direction = lam / np.abs(lam)
    s = reach * np.geomspace(1e-9, 1.0, samples)
    outside = rho(s[None, :] * direction[:, None]) > 1.0 + 1e-12
    first = np.where(outside.any(axis=1), outside.argmax(axis=1), samples)
    inner = np.where(first > 0, s[np.maximum(first - 1, 0)], 0.0)
    outer = np.where(first < samples, s[np.minimum(first, samples - 1)], reach)
    for _ in range(bisections):
        middle = 0.5 * (inner + outer)
        out = rho(middle * direction) > 1.0 + 1e-12
        inner, outer = np.where(out, inner, middle), np.where(out, middle, outer)
    return np.where(first > 0, inner, 0.0) / np.abs(lam)


def dt_limit(integrator, eigenvalues):
    """Largest stable dt (s) of explicit ``integrator`` for the operator's ``eigenvalues`` (s^-1)."""
    return float(ray_limits(integrator, eigenvalues).min())


def arnoldi_fastest(A, v0, count=_FAST_COUNT, max_steps=300, rtol=1e-9):
    """The ``count`` Ritz values of largest modulus of A from Arnoldi with full reorthogonalisation
    started at v0, stopped once Euler's limit over them, min 2 |Re lambda| / |lambda|^2, changes by
    less than rtol over 10 steps (the non-symmetric counterpart of ``stability.lanczos_extreme``:
    the Ritz values settle long before ARPACK's residual test on a clustered spectrum's edge)."""
    n = A.shape[0]
    steps = min(max_steps, n)
    basis = np.empty((steps + 1, n))
    H = np.zeros((steps + 1, steps))
    basis[0] = v0 / np.linalg.norm(v0)
    previous = None
    for j in range(steps):
        w = A @ basis[j]
        for _ in range(2):  # twice is enough (Kahan)
            c = basis[: j + 1] @ w
            w -= basis[: j + 1].T @ c
            H[: j + 1, j] += c
        beta = H[j + 1, j] = np.linalg.norm(w)
        done = beta <= 1e-14 * np.abs(H[: j + 1, : j + 1]).max() or j + 1 == steps
        if (j + 1) % 10 == 0 or done:
            ritz = scipy.linalg.eigvals(H[: j + 1, : j + 1])
            ritz = ritz[np.argsort(-np.abs(ritz))[:count]]
            limit = np.min(-2.0 * ritz.real / np.abs(ritz) ** 2)
            if done or (previous is not None and abs(limit - previous) <= rtol * abs(limit)):
                return ritz
            previous = limit
        basis[j + 1] = w / beta
    return ritz


def extreme_eigenvalues(A, start):
    """(eigenvalues that set the explicit limits, the slowest mode's rate) of non-symmetric sparse A,
    s^-1: every eigenvalue below _DENSE_BELOW unknowns, else the Ritz values of largest modulus
    (``arnoldi_fastest`` from ``start``); the slowest rate is the largest real part (above: ARPACK
    shift-invert about 0, where the spectrum is not clustered)."""
    if A.shape[0] < _DENSE_BELOW:
        values = scipy.linalg.eigvals(A.toarray())
        return values, float(values.real.max())
    import scipy.sparse.linalg as spla

    slow = spla.eigs(A.tocsc(), k=1, sigma=0.0, which="LM", return_eigenvectors=False)
    return arnoldi_fastest(A, start), float(slow.real.max())
