"""How far a flow has taken particles from a lattice (``disorder``): off the hot path, numpy and
scipy over the compiled right-hand sides' pieces."""
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from ..sph.kernels import SUPPORT_FACTORS, flag_of
from .flows import wrap_into
from .heat import brookshaw_weights, moment_matrices
from .neighbour_lists import periodic_pairs


@dataclass(frozen=True)
class Disorder:
    """How far particles are from a lattice, three ways (dimensionless).

    spacing_ratio: the largest nearest-neighbour spacing over the smallest (1 on a lattice);
    condition: the largest 2-norm condition number of the consistent Laplacian's Jacobi-scaled
    (unit-diagonal) moment matrices, those ``consistent_rhs`` factorises;
    brookshaw_error: max_i |L_i - 4| / 4, L_i Brookshaw's Laplacian of |r - r_i|^2 about particle
    i (exactly 4): the disorder's own error, |S - 1| on a lattice (``lattice_factor``).
    """

    spacing_ratio: float
    condition: float
    brookshaw_error: float


def disorder(x, y, L, kernel, h, volume):
    """The ``Disorder`` of particles at (x, y) (cm) in the periodic box [0, L)^2, for ``kernel``
    with smoothing length h (cm) and particle volume (cm^2). Not hot: numpy and scipy."""
    x, y = (wrap_into(np.ascontiguousarray(v, float), L, np.empty(len(v))) for v in (x, y))
    flag = flag_of(kernel)
    spacing = cKDTree(np.c_[x, y], boxsize=(L, L)).query(np.c_[x, y], k=2)[0][:, 1]
    pi, pj = periodic_pairs(x, y, L, SUPPORT_FACTORS[flag] * h, Ly=L)
    upper = moment_matrices(x, y, pi, pj, flag, h, volume, L, np.arange(x.size), L)
    M = np.empty((x.size, 5, 5))
    rows, columns = np.triu_indices(5)
    M[:, rows, columns] = upper
    M[:, columns, rows] = upper
    diagonal = np.diagonal(M, axis1=1, axis2=2)
    fits = (diagonal > 0.0).all(axis=1)  # a zero moment (collinear neighbours): singular
    scale = 1.0 / np.sqrt(diagonal[fits])
    condition = np.full(x.size, np.inf)
    condition[fits] = np.linalg.cond(scale[:, :, None] * M[fits] * scale[:, None, :])
    K, r2 = brookshaw_weights(x, y, pi, pj, flag, h, volume, 1.0, L, L)
    # About i, T_i - T_j = -r_ij^2, and the same about j: each pair adds -K r^2 to both.
    lap = np.bincount(pi, -K * r2, x.size) + np.bincount(pj, -K * r2, x.size)
    return Disorder(spacing_ratio=float(spacing.max() / spacing.min()),
                    condition=float(condition.max()),
                    brookshaw_error=float(np.abs(lap - 4.0).max() / 4.0))
