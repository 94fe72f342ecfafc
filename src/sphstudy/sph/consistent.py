"""The consistent Laplacian: exact for every quadratic field at every evolving particle.

A weighted least-squares second derivative with the SPH kernel as weight (the generalised finite
difference / MSPH family: Benito, Urena & Gavete 2001, Appl. Math. Model. 25:1039; Zhang & Batra
2004, Comput. Mech. 34:137, with test functions W P_k). For particle i and neighbours j (real and
ghost) with offsets xi_j = (x_j - x_i) / h and the basis P(xi) = (xi_x, xi_y, xi_x^2/2, xi_x xi_y,
xi_y^2/2), the Taylor expansion T_j - T_i = P(xi_j) . D_i + O(h^3), D_i = (h T_x, h T_y, h^2 T_xx,
h^2 T_xy, h^2 T_yy), is solved in the weighted least-squares sense:

    M_i D_i = sum_j V_j W_ij P(xi_j) (T_j - T_i),   M_i = sum_j V_j W_ij P(xi_j) P(xi_j)^T.

The Laplacian is (D_3 + D_5) / h^2, so f_i = alpha sum_j a_ij (T_j - T_i) with
a_ij = V_j W_ij (beta_i . P(xi_j)) / h^2, beta_i = M_i^-1 (0, 0, 1, 0, 1). For a quadratic the
expansion has no remainder, so the Laplacian is exact whatever the layout of the neighbours
(truncated supports at walls included) as long as M_i is invertible. The weights are exact for
constants, hence of ``operator.fold``'s pair form K_ij = -alpha a_ij, but K_ij != K_ji: the
operator is not symmetric and some a_ij are negative (docs/consistent.md).
"""
import math

import numpy as np
from numba import njit

from ..common import jit_cache  # noqa: F401  (first: sets numba's cache folder before any @njit)
from ..common.parameters import CaseError

# The one singularity criterion of a moment matrix, for the fixed operator (``conditioned``) and
# the moving particles' compiled solve alike (``scaled_cholesky``): some squared pivot of its
# Cholesky factorisation is not above this times its largest diagonal entry. Each squared pivot is
# at least the smallest eigenvalue and the largest diagonal entry at most the largest, so this
# refuses a matrix whose neighbours are too few or too nearly on one conic through the particle to
# fix five derivatives (h/dx <= 1/sqrt(2) on a lattice), and a moment that is merely tiny (the
# diagonal neighbours just inside the support), which a Jacobi-scaled test alone would pass.
SMALLEST_PIVOT = 1e-10


def basis(xi_x, xi_y):
    """P(xi) = (xi_x, xi_y, xi_x^2/2, xi_x xi_y, xi_y^2/2), shape (..., 5): the Taylor monomials."""
    return np.stack([xi_x, xi_y, 0.5 * xi_x**2, xi_x * xi_y, 0.5 * xi_y**2], axis=-1)


def moment_matrices(qi, P, weight, count):
    """M_q = sum over q's pairs of weight P P^T, shape (count, 5, 5)."""
    outer = (weight[:, None, None] * P[:, :, None] * P[:, None, :]).reshape(qi.size, 25)
    M = np.stack([np.bincount(qi, weights=outer[:, k], minlength=count) for k in range(25)], axis=1)
    return M.reshape(count, 5, 5)


def fits_on_lattice(kernel, h_over_dx):
    """Whether an interior particle of a square lattice (spacing 1, h = ``h_over_dx``) has a moment
    matrix conditioned well enough to fit (``conditioned``, as ``pair_weights`` tests): a case's
    planning check, without building it. Near the bound sqrt(2) / support factor the weight of the
    diagonal neighbours is tiny and the matrix ill conditioned although they are in reach."""
    reach = int(kernel.support_factor * h_over_dx) + 1
    x, y = np.meshgrid(np.arange(-reach, reach + 1.0), np.arange(-reach, reach + 1.0))
    r = np.hypot(x, y).ravel()
    near = (r > 0) & (r < kernel.support_factor * h_over_dx)
    P = basis(x.ravel()[near] / h_over_dx, y.ravel()[near] / h_over_dx)
    M = moment_matrices(np.zeros(near.sum(), int), P, kernel.value(r[near], h_over_dx), 1)
    return bool(conditioned(M)[0])


def conditioned(M):
    """For each moment matrix of ``M`` (count, 5, 5), whether it passes ``scaled_cholesky``: its
    neighbours fix the five derivatives."""
    return _each_factorable(np.ascontiguousarray(M, dtype=float))


@njit(cache=True)
def _each_factorable(M):
    ok = np.empty(M.shape[0], np.bool_)
    L = np.empty((5, 5))
    s = np.empty(5)
    for q in range(M.shape[0]):
        L[:, :] = M[q]
        ok[q] = scaled_cholesky(L, s)
    return ok


@njit(cache=True, inline="always")
def scaled_cholesky(L, s):
    """Whether the symmetric 5 x 5 matrix M, its lower triangle in ``L``, is regular by the one
    criterion (``SMALLEST_PIVOT``); in place: s = 1 / sqrt(diag M), L = the lower Cholesky factor
    of S M S (S = diag s), the factorisation the moving particles' solve goes on with. M's own
    squared pivots are S M S's times M's diagonal entries. False at once for a diagonal entry not
    positive (a zero moment: collinear neighbours) or a pivot too small (L and s then unfinished)."""
    largest = 0.0
    for a in range(5):
        if not L[a, a] > 0.0:
            return False
        s[a] = 1.0 / math.sqrt(L[a, a])
        largest = max(largest, L[a, a])
    for a in range(5):
        for b in range(a + 1):
            v = L[a, b] * s[a] * s[b]
            for c in range(b):
                v -= L[a, c] * L[b, c]
            if a == b:
                if not v * L[a, a] > SMALLEST_PIVOT * largest:  # L[a, a]: still M's entry
                    return False
                L[a, a] = math.sqrt(v)
            else:
                L[a, b] = v / L[b, b]
    return True


def pair_weights(qi, rx, ry, r, kernel, h, volume, alpha):
    """Pair weights K_qp (s^-1) of the consistent Laplacian in ``operator.fold``'s form
    f_q = sum_p K_qp (T_q - T_p), for the pairs of ``operator.sph_pairs`` (r = x_q - x_p).

    K_qp = -alpha V W_qp (beta_q . P(xi_qp)) / h^2, beta_q = M_q^-1 (0, 0, 1, 0, 1) (module doc).
    ``h``: one smoothing length, or each pair's; W_qp takes the pair's, while the offsets xi are in
    units of one length per particle q, the largest h of its pairs (one D_q per particle, so the
    fit stays exact on quadratics). Raises CaseError if some particle's neighbours cannot fix a
    quadratic.
    """
    count = int(qi.max()) + 1 if qi.size else 0
    h_pair = np.broadcast_to(np.asarray(h, dtype=float), qi.shape)
    scale = np.zeros(count)
    np.maximum.at(scale, qi, h_pair)
    h = scale[qi]
    P = basis(-rx / h, -ry / h)  # offsets of the neighbour from the particle, in units of h
    weight = volume * kernel.value(r, h_pair)
    M = moment_matrices(qi, P, weight, count)
    if count and not conditioned(M).all():
        raise CaseError("<<h_over_dx>> too small for <<laplacian=consistent>>: some particle has too "
                        "few neighbours to fix a quadratic (on a lattice it needs h/dx > 0.71)")
    beta = np.linalg.solve(M, np.broadcast_to([0.0, 0.0, 1.0, 0.0, 1.0], (count, 5))[..., None])[..., 0]
    return -alpha * weight * np.einsum("pk,pk->p", beta[qi], P) / (h * h)
