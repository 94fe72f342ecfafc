"""The implicit integrators on a fixed operator: the theta-method, its matrix factorised once per
case with SuperLU. Unconditionally stable, they stop only on non-finite values: Crank-Nicolson's
bounded ringing leaves the maximum principle's band legally (its largest excursion is returned).
"""
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .loops import Integration, band_excess


def theta_method(theta, op, u0, dt, out_steps, lo, hi, tolerance, progress):
    """The theta-method: (I - theta dt A) u^{k+1} = (I + (1 - theta) dt A) u^k + dt b, to the
    ascending steps ``out_steps``, stopping only on a non-finite value (see the module doc)."""
    A, b = op.A, op.b
    eye = sp.identity(A.shape[0], format="csc")
    # For symmetric A, I - theta dt A is symmetric positive definite: a symmetric ordering
    # without pivoting halves SuperLU's fill (and its solve time) against the default column
    # ordering. A non-symmetric A (the consistent Laplacian) takes the general, pivoting options.
    symmetric = dict(permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                     options={"SymmetricMode": True})
    solve = spla.splu((eye - theta * dt * A).tocsc(),
                      **(symmetric if op.symmetric else {})).solve
    explicit_part = (eye + (1.0 - theta) * dt * A).tocsr()
    u = u0.copy()
    snapshots = np.empty((len(out_steps), u.size))
    wanted = {int(s): k for k, s in enumerate(out_steps)}
    worst = 0.0
    for step in range(1, int(out_steps[-1]) + 1):
        u = solve(explicit_part @ u + dt * b)
        excess = band_excess(u, lo, hi)
        if excess == np.inf:
            return Integration(snapshots[: np.searchsorted(out_steps, step)], step, excess)
        worst = max(worst, excess)
        if step in wanted:
            snapshots[wanted[step]] = u
        progress(step)
    return Integration(snapshots, 0, worst)
