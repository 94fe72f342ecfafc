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
import numpy as np

from ..common.parameters import CaseError
from .moment_cholesky import scaled_cholesky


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
    return scaled_cholesky(M[0].copy(), np.empty(5))  # the one test, uncompiled: one matrix


def conditioned(M):
    """For each moment matrix of ``M`` (count, 5, 5), whether it passes the one test of the moving
    particles' solve too (``moment_cholesky.scaled_cholesky``): its neighbours fix the five
    derivatives. The compiled test (``compiled_moments``, with numba) is imported here: every
    case's checks import this module, and only a consistent case's build calls it."""
    from .compiled_moments import each_factorable
    return each_factorable(np.ascontiguousarray(M, dtype=float))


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
