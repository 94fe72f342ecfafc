"""Lagrangian SPH on particles whose positions are known in closed form (the channel's rows; any
closed-form ``Scene.motion``), a problem of the one case driver (``moving_solver``'s module doc):
the neighbour search the motion declares (``particle_heat``), and dt limited by the operator frozen
at the layouts of the strains (``frozen_limit``, on a periodic patch of the channel, every
eigenvalue from a dense solver); SPH has no CFL limit, since the particles move exactly.
"""
import functools
import math

import numpy as np
import scipy.linalg

from ..common.jit_cache import stored
from ..methods import stability
from ..methods.operators import fold, restrict
from ..motion import heat, neighbour_lists
from ..scenes import SCENES
from ..sph.kernels import KERNELS
from ..sph.laplacians import LAPLACIANS
from ..sph.particles import Lattice, no_ghosts
from ..stepping import nonsymmetric
from ..stepping.timestep import MAX_STRAIN_PER_STEP
from .moving_solver import Stepped, dt_limits

# The frozen operator's stability limit is sampled at these strains (``moving_solver``'s module doc).
STABILITY_STRAINS = np.linspace(0.0, 0.5, 6)
# The frozen operators' spectra are taken on a periodic patch of the channel, this many rows wall to
# wall and at least this many columns, with the case's kernel, h/dx and Laplacian: their fastest
# modes are a few spacings long, so the patch's spectrum edge is the channel's (tested to within
# 1 %), and its every eigenvalue comes from a dense solver.
PATCH_ROWS = 21
PATCH_COLUMNS = 24


class Lagrangian(Stepped):
    """Lagrangian SPH on particles whose positions are known in closed form (the scene's
    ``particles``), their neighbour search chosen by the scene's ``motion`` (``particle_heat``)."""

    breakdowns = (heat.SingularMoments, *Stepped.breakdowns)

    def __init__(self, case, scene):
        self.case, self.scene = case, scene
        support = KERNELS[case.kernel].support(case.h)
        self.particles = scene.particles(case, support if case.ghost else 0.0)
        p = self.particles
        held = np.full(p.motion.x0.size, float(scene.held_temperature(case)))
        motion = scene.motion(case)
        self.heat = particle_heat(motion, p, held, case)
        x, y = p.motion.positions(0.0)
        self.u0 = scene.initial(case, x[p.evolving], y[p.evolving])
        self.f = self.heat
        self.row, self.column = p.row[p.evolving], p.column[p.evolving]
        self.dx, self.nx = case.dx, p.nx
        self.wall_rows = (0, case.n - 1)
        self.monotone = case.laplacian == "brookshaw"
        rate = motion.rate
        # The frozen operators' eigenvalues scale as alpha / dx^2 (their weights do): the limit of
        # a patch of unit spacing and diffusivity, once per kernel, Laplacian, h/dx, ghost, integrator
        # and whether it shears (stored on disk: jit_cache.stored).
        unit = frozen_limit(scene.name, case.kernel, case.laplacian, case.h_over_dx, case.ghost,
                            case.integrator, rate > 0)
        self.limits = dt_limits({"frozen_operator": unit * case.dx**2 / case.alpha})
        self.accuracy = {"dt_strain_per_step": MAX_STRAIN_PER_STEP / rate} if rate else {}
        needed = np.zeros(x.size, bool)
        needed[p.evolving] = True
        within = neighbour_lists.periodic_pairs(x, y, p.motion.Lx, support * (1.0 - 1e-12), needed)
        counts = np.bincount(np.concatenate(within), minlength=x.size)[p.evolving]
        self.counts = {"n_particles": p.motion.x0.size, "n_interior": p.evolving.size,
                      "n_ghosts": p.motion.x0.size - p.evolving.size - 2 * p.nx,
                      "neighbours_min": int(counts.min()), "neighbours_max": int(counts.max()),
                      "neighbours_mean": float(counts.mean()),
                      "dt_limit_monaghan_cleary": stability.monaghan_cleary_limit(case.h, case.alpha)}

    def positions(self, t, state):
        x, y = self.particles.motion.positions(t)
        return x[self.particles.evolving], y[self.particles.evolving]


def particle_heat(motion, p, held, case):
    """The right-hand side f(t, u, out) of particles ``p`` moving by a closed-form ``motion`` (a
    scene's ``Motion``): rows that move rigidly take one stencil per row (``heat.ShearedRowsHeat``,
    no neighbour list); any other motion the pairs of a list rebuilt when the particles have moved
    far enough (``heat.MovingHeat`` over its own ``neighbour_lists.DisplacementList``, periodic in
    x as the particles' motion is), which needs no bound from the flow. ``held``: the temperature of
    every particle (the held ones' are used)."""
    if motion.rigid_rows:
        return heat.ShearedRowsHeat(p.motion, p.nx, p.evolving, held, case.laplacian, case.kernel, case.h,
                                    p.volume, case.alpha)
    return heat.MovingHeat(p.motion, p.evolving, held, case.laplacian, case.kernel, case.h, p.volume, case.alpha)


@functools.lru_cache(maxsize=None)
@stored
def frozen_limit(scene, kernel, laplacian, h_over_dx, ghost, integrator, sheared):
    """The explicit stability limit of ``integrator`` for the operator of ``laplacian`` frozen at
    the layouts of strains STABILITY_STRAINS (only strain 0 unless ``sheared``), the smallest of
    them, on a periodic patch of the channel of scene ``scene`` (its name) with dx = 1 and alpha = 1
    (so in units of dx^2 / alpha; ``moving_solver``'s module doc): every eigenvalue of each, from a
    dense solver."""
    support = KERNELS[kernel].support(h_over_dx)
    columns = max(PATCH_COLUMNS, math.ceil(3.0 * support) + 1)  # 3 supports across: the periodic search
    patch = SCENES[scene].patch(PATCH_ROWS, columns, support if ghost else 0.0)
    return min(explicit_limit(integrator, operator(patch, strain, laplacian, kernel, h_over_dx, 1.0))
               for strain in (STABILITY_STRAINS if sheared else [0.0]))


def operator(p, t, laplacian, kernel, h, alpha):
    """The SPH operator of the moving particles ``p`` frozen at their positions of time t: A over
    the evolving ones (s^-1), assembled as the fixed scenes' (``operator.fold``, ``restrict``)."""
    x, y = p.motion.positions(t)
    needed = np.zeros(x.size, bool)
    needed[p.evolving] = True
    pi, pj = neighbour_lists.periodic_pairs(x, y, p.motion.Lx, KERNELS[kernel].support(h), needed)
    # Directed pairs (evolving q, any p) in the fold's form, offsets r = x_q - x_p (minimum image).
    q_of = np.full(x.size, -1)
    q_of[p.evolving] = np.arange(p.evolving.size)
    first, second = np.concatenate([pi, pj]), np.concatenate([pj, pi])
    keep = q_of[first] >= 0
    first, second = first[keep], second[keep]
    order = np.lexsort((second, q_of[first]))
    first, second = first[order], second[order]
    rx = x[first] - x[second]
    rx -= p.motion.Lx * np.round(rx / p.motion.Lx)
    ry = y[first] - y[second]
    qi = q_of[first]
    K = LAPLACIANS[laplacian](qi, rx, ry, np.hypot(rx, ry), KERNELS[kernel], h, p.volume, alpha)
    held = np.ones(x.size, bool)
    held[p.evolving] = False
    lat = Lattice(x=x, y=y, nx=p.nx, ny=p.n, dx=p.dx, L=p.nx * p.dx, H=(p.n - 1) * p.dx, held=held,
                  site=np.full(x.size, -1))
    return restrict(lat, *fold(lat, no_ghosts(), qi, second, K), 0.0)


def explicit_limit(integrator, op):
    """The explicit stability limit (s) of ``integrator`` for the frozen operator ``op``: from
    every eigenvalue (a patch's: a dense solver)."""
    dense = op.A.toarray()
    if op.symmetric:
        return stability.dt_limit(integrator, abs(scipy.linalg.eigvalsh(dense)[0]))
    return nonsymmetric.dt_limit(integrator, scipy.linalg.eigvals(dense))
