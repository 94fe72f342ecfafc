"""SPH Laplacians: pair weights K_qp (s^-1) of f_q = sum_p K_qp (T_q - T_p), from the pairs of
``operator.sph_pairs`` (interior particle q, offsets r = x_q - x_p and distances), the kernel, h
(each pair's, h_qp = (h_q + h_p) / 2, or one for all), the volume and alpha. A new Laplacian is one
function added to ``LAPLACIANS``; they are vectorised numpy (the operator is assembled once per case).
"""
from . import consistent


def brookshaw(r, dwdr, volume, alpha):
    """Pair weights K_ij of Brookshaw's Laplacian (the paper's eq. 10), s^-1.

    f_i = sum_j K_ij (T_i - T_j), K_ij = 2 alpha V_j (r_ij . grad_i W_ij) / r_ij^2
        = 2 alpha V_j W'(r_ij) / r_ij (negative: heat flows from hot to cold).
    """
    return 2.0 * alpha * volume * dwdr / r


def brookshaw_pairs(qi, rx, ry, r, kernel, h, volume, alpha):
    """``brookshaw`` on the pairs of ``sph_pairs``: each pair's weight depends on that pair alone."""
    return brookshaw(r, kernel.dwdr(r, h), volume, alpha)


LAPLACIANS = {"brookshaw": brookshaw_pairs, "consistent": consistent.pair_weights}
# Laplacians whose pair sum is conservative (K_qp = K_pq, f summing to zero over the particles), so
# that a wall without images acts as an insulated one; the others impose no condition there.
CONSERVATIVE = ("brookshaw",)
