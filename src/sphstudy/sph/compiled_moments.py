"""``moment_cholesky.scaled_cholesky`` compiled, the one singularity test of a moment matrix, for the
moving particles' solve (``scaled_cholesky``, inlined in their loops) and the fixed operator's
matrices (``each_factorable``, ``consistent.conditioned``): both paths refuse a matrix by the same
criterion, from one source.
"""
import numpy as np
from numba import njit

from ..common import jit_cache  # noqa: F401  (first: sets numba's cache folder before any @njit)
from . import moment_cholesky

scaled_cholesky = njit(cache=True, inline="always")(moment_cholesky.scaled_cholesky)


@njit(cache=True)
def each_factorable(M):
    """For each moment matrix of ``M`` (count, 5, 5, contiguous floats), whether it passes
    ``scaled_cholesky`` (``consistent.conditioned``)."""
    ok = np.empty(M.shape[0], np.bool_)
    L = np.empty((5, 5))
    s = np.empty(5)
    for q in range(M.shape[0]):
        L[:, :] = M[q]
        ok[q] = scaled_cholesky(L, s)
    return ok
