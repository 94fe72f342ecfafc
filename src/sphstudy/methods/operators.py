"""The SPH heat-conduction operator, assembled once per case as a sparse matrix.

For the interior particles, dT/dt = f(T) = A @ T_interior + b (docs/method.md, "The Laplacian"), where the edge
particles (held at the wall temperature) and the ghosts (linear in the real temperatures) are
folded into A and b. Units: A in s^-1, b in degree_Celsius s^-1. ``sph_method`` and ``fd_method``
build a case's operator (the records of ``spatial.METHODS`` call them).
"""
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ..sph import spmv
from ..sph.kernels import KERNELS
from ..sph.laplacians import LAPLACIANS
from ..sph.neighbours import pairs_within
from ..sph.particles import no_ghosts
from ..scenes import SCENES
from .smoothing import smoothing_lengths


def is_symmetric(A):
    """Whether sparse A equals its transpose to round-off (1e-12 of its largest entry)."""
    return abs(A - A.T).max() <= 1e-12 * abs(A).max()


@dataclass(frozen=True)
class Operator:
    """f(T) = A @ T_interior + b, the neighbour statistics of the interior particles, and whether A
    is symmetric (decided once: the stability analysis, the band check and SuperLU all ask)."""

    A: sp.csr_matrix  # (N_interior, N_interior), s^-1
    b: np.ndarray  # (N_interior,), degree_Celsius s^-1
    neighbours: np.ndarray  # (N_interior,) real + ghost neighbours within the support, self excluded
    parts: spmv.Plan  # A split for the explicit integrators' hot loop
    symmetric: bool = field(init=False)

    def __post_init__(self):
        object.__setattr__(self, "symmetric", is_symmetric(self.A))


def sph_pairs(lat, ghosts, kernel, laplacian, h, alpha):
    """Interior particle q, neighbour p (real, or ghost numbered after the reals) and weight K_qp of
    every SPH pair within the kernel's support.

    ``h`` (cm): one smoothing length, or one per real particle (``smoothing.smoothing_lengths``);
    a ghost carries its source's, and a pair takes h_qp = (h_q + h_p) / 2, within whose support
    it must lie. The search reaches the support of the largest h. With every h equal this is the
    constant-h operator exactly (the distance test is the search's own, r^2 < support^2)."""
    px = np.concatenate([lat.x, ghosts.x])
    py = np.concatenate([lat.y, ghosts.y])
    h_real = np.broadcast_to(np.asarray(h, dtype=float), lat.x.shape)
    h_all = np.concatenate([h_real, h_real[ghosts.source]])
    rows = lat.interior
    qi, pj = pairs_within(lat.x[rows], lat.y[rows], px, py, kernel.support(h_all.max()))
    h_pair = 0.5 * (h_real[rows][qi] + h_all[pj])
    rx, ry = lat.x[rows][qi] - px[pj], lat.y[rows][qi] - py[pj]
    inside = rx * rx + ry * ry < kernel.support(h_pair) ** 2
    qi, pj, rx, ry, h_pair = qi[inside], pj[inside], rx[inside], ry[inside], h_pair[inside]
    r = np.hypot(rx, ry)
    return qi, pj, LAPLACIANS[laplacian](qi, rx, ry, r, kernel, h_pair, lat.volume, alpha)


def fold(lat, ghosts, qi, pj, K):
    """Interior rows over all real columns, f = M @ T_real + c, from pair weights f_q = sum K (T_q - T_p).

    Returns (M, c, neighbours). A ghost g of particle s adds K_qg (T_q - offset_g - sign_g T_s).
    """
    rows = lat.interior
    n_real = lat.x.size
    is_ghost = pj >= n_real
    g = pj[is_ghost] - n_real
    column = np.where(is_ghost, 0, pj)
    column[is_ghost] = ghosts.source[g]
    coefficient = -K
    coefficient[is_ghost] *= ghosts.sign[g]
    diagonal = np.bincount(qi, weights=K, minlength=rows.size)
    M = sp.csr_matrix(
        (np.concatenate([coefficient, diagonal]),
         (np.concatenate([qi, np.arange(rows.size)]), np.concatenate([column, rows]))),
        shape=(rows.size, n_real),
    )
    M.sum_duplicates()
    c = -np.bincount(qi[is_ghost], weights=K[is_ghost] * ghosts.offset[g], minlength=rows.size)
    return M, c, np.bincount(qi, minlength=rows.size)


def assemble_full(lat, ghosts, kernel, laplacian, h, alpha):
    """The SPH operator's interior rows over all real columns: (M, c, neighbours) of ``fold``
    (``h``: one, or one per real particle, as in ``sph_pairs``)."""
    return fold(lat, ghosts, *sph_pairs(lat, ghosts, kernel, laplacian, h, alpha))


def restrict(lat, M, c, neighbours, edge_temperature):
    """The operator on the interior unknowns, with the edge particles at ``edge_temperature``."""
    edge = np.flatnonzero(lat.held)
    A = M[:, lat.interior].tocsr()
    b = M[:, edge] @ np.full(edge.size, float(edge_temperature)) + c
    A.sort_indices()
    return Operator(A=A, b=b, neighbours=neighbours, parts=spmv.plan(A))


def assemble(lat, ghosts, kernel, laplacian, h, alpha, edge_temperature):
    """The SPH operator on the interior unknowns, with the edge particles at ``edge_temperature``."""
    return restrict(lat, *assemble_full(lat, ghosts, kernel, laplacian, h, alpha), edge_temperature)


def sph_method(case):
    """(lattice, operator, ghosts) of SPH: the scene's particles, the case's kernel, Laplacian and
    smoothing lengths (constant, or varying towards the walls: ``smoothing``), with the scene's
    ghosts if asked for, imaging every particle within the largest support of a wall."""
    scene, kernel = SCENES[case.scene], KERNELS[case.kernel]
    lat = scene.particles(case)
    h = smoothing_lengths(case, lat.x, lat.y)
    ghosts = scene.ghosts(case, lat, kernel.support(h.max())) if case.ghost else no_ghosts()
    op = assemble(lat, ghosts, kernel, case.laplacian, h, case.alpha, scene.held_temperature(case))
    return lat, op, ghosts


def fd_method(case):
    """(lattice, operator, ghosts) of the scene's grid reference (``Scene.fd``: five-point finite
    differences with each wall's ghost-node rule on a rectangle)."""
    scene = SCENES[case.scene]
    lat, ghosts, pairs = scene.fd(case)
    return lat, restrict(lat, *fold(lat, ghosts, *pairs), scene.held_temperature(case)), ghosts
