"""Lagrangian SPH on particles a flow carries (the cellular box), a problem of the one case driver
(``moving_solver``'s module doc): positions integrated with T, the remedies of disordered particles
after a step (``remedies``), their disorder at each output time (``disorder``), and dt limited by
the lattice operator's symbol (``lattice_limit``).
"""
import functools
import math

import numpy as np

from ..common.jit_cache import stored
from ..methods import stability
from ..motion import disorder, flows, heat, remedies
from ..sph.kernels import KERNELS
from ..sph.laplacians import LAPLACIANS
from ..stepping import nonsymmetric
from ..stepping.timestep import MAX_STRAIN_PER_STEP
from .moving_solver import Breakdown, BoxLattice, dt_limits


class FlowParticles(BoxLattice):
    """Lagrangian SPH on particles the flow carries: their positions are unknowns integrated with
    T by the same Runge-Kutta stages (``heat.FlowHeat``: every stage at its own positions, the
    pairs from a list rebuilt by the displacements), and after a step the case's remedies
    (``remedies``): a remeshing onto the lattice every ``remesh_every`` steps, a Fickian shift
    after every step. dt: the lattice operator's limit (``lattice_limit``; the particles
    disorder from there, which the band check watches) and the strain per step."""

    breakdowns = (heat.SingularMoments, *BoxLattice.breakdowns)

    def __init__(self, case, scene):
        super().__init__(case, scene)
        count = self.n * self.n
        self.heat = heat.FlowHeat(case.laplacian, case.kernel, case.h, self.dx**2, case.alpha, self.L,
                                    scene.speed(case), count)
        self.f = self.heat
        self.u0 = np.concatenate([scene.initial(case, self.x0, self.y0), self.x0, self.y0])
        self.checked = count
        self.after_step = self._remedies if (case.remesh_every or case.shifting != "none") else None
        self.remeshes = self.shifts = 0
        # Brookshaw's weights are positive; a remeshing or a Taylor-corrected shift interpolates.
        self.monotone = case.laplacian == "brookshaw" and self.after_step is None
        unit = lattice_limit(case.integrator, case.kernel, case.laplacian, case.h_over_dx, self.n)
        self.limits = dt_limits({"lattice_operator": unit * self.dx**2 / case.alpha})
        self.accuracy = {"dt_strain_per_step": MAX_STRAIN_PER_STEP / self.rate} if self.rate else {}
        neighbours = math.pi * (KERNELS[case.kernel].support(case.h) / self.dx) ** 2
        self.counts = {"n_particles": count, "n_interior": count, "n_ghosts": 0,
                      "neighbours_min": np.nan, "neighbours_max": np.nan, "neighbours_mean": neighbours,
                      "dt_limit_monaghan_cleary": stability.monaghan_cleary_limit(case.h, case.alpha)}

    def _remedies(self, step, t, state):
        """The post-step tools: remesh (the particles back on the lattice with their heat
        interpolated), else shift (moved down the concentration gradient, T Taylor-corrected)."""
        T, x, y = self.heat.split(state)
        if self.case.remesh_every and step % self.case.remesh_every == 0:
            try:
                T[:] = remedies.remesh(flows.wrap_into(x, self.L, np.empty_like(x)),
                                       flows.wrap_into(y, self.L, np.empty_like(y)), T, self.L, self.n)
            except ValueError as failed:  # the flow map no longer invertible on the lattice
                raise Breakdown(f"remeshing at t = {t:g} s: {failed}", t) from None
            x[:], y[:] = self.x0, self.y0
            self.remeshes += 1
        elif self.case.shifting == "fickian":
            wx = flows.wrap_into(x, self.L, np.empty_like(x))
            wy = flows.wrap_into(y, self.L, np.empty_like(y))
            pi, pj = self.heat.neighbours.pairs(wx, wy)
            x[:], y[:], T[:] = remedies.fickian_shift(wx, wy, T, pi, pj, self.heat.flag, self.case.h,
                                                      self.dx**2, self.L)
            self.shifts += 1

    def positions(self, t, state):
        _, x, y = self.heat.split(state)
        return (flows.wrap_into(np.array(x), self.L, np.empty(x.size)),
                flows.wrap_into(np.array(y), self.L, np.empty(y.size)))

    def diagnostics(self, case, states):
        """The particles' disorder at each output time (``disorder.disorder``), and the work of the
        neighbour list and the remedies."""
        measures = [disorder.disorder(*self.positions(0.0, state), self.L, case.kernel, case.h, self.dx**2)
                    for state in states]
        words = {"spacing_ratio": "largest over smallest nearest-neighbour spacing",
                 "moment_condition": "largest condition number of the consistent Laplacian's "
                                     "scaled moment matrices",
                 "quadratic_error": "max |L(|r|^2) - 4| / 4 of Brookshaw's Laplacian (the disorder's own error)"}
        values = {"spacing_ratio": [m.spacing_ratio for m in measures],
                  "moment_condition": [m.condition for m in measures],
                  "quadratic_error": [m.brookshaw_error for m in measures]}
        return {name: ("time", np.array(values[name]), {"long_name": words[name], "units": "1"})
                for name in words}


@functools.lru_cache(maxsize=None)
@stored
def lattice_limit(integrator, kernel, laplacian, h_over_dx, n):
    """The explicit stability limit of ``integrator`` for the SPH operator of ``laplacian`` on the
    periodic n x n lattice, in units of dx^2 / alpha: the operator is a convolution there, so its
    eigenvalues are its stencil's symbol sum_o K_o (1 - exp(i k . o)) at the lattice's n x n wave
    numbers k = 2 pi m / n, every one of them (the stencil from ``laplacians``, one particle's)."""
    reach = KERNELS[kernel].support(h_over_dx)
    span = int(math.ceil(reach))
    a, b = np.meshgrid(np.arange(-span, span + 1.0), np.arange(-span, span + 1.0))
    a, b = a.ravel(), b.ravel()
    r = np.hypot(a, b)
    inside = (r > 0) & (r < reach)
    rx, ry, r = -a[inside], -b[inside], r[inside]  # r = x_q - x_p for the neighbour p = q + (a, b)
    K = LAPLACIANS[laplacian](np.zeros(r.size, np.int64), rx, ry, r, KERNELS[kernel], h_over_dx, 1.0, 1.0)
    k = 2.0 * np.pi * np.fft.fftfreq(n)
    kx, ky = np.meshgrid(k, k)
    phase = np.exp(1j * (kx.ravel()[:, None] * a[inside] + ky.ravel()[:, None] * b[inside]))
    eigenvalues = (K * (1.0 - phase)).sum(axis=1)[1:]  # k = 0 first: the constant, eigenvalue 0
    # A lattice's stencils are point-symmetric (K_o = K_-o, the consistent one's too, as every
    # particle's neighbourhood is), so the symbol is real: the limit is the spectral radius'.
    if np.abs(eigenvalues.imag).max() <= 1e-12 * np.abs(eigenvalues).max():
        return stability.dt_limit(integrator, float(np.abs(eigenvalues.real).max()))
    return nonsymmetric.dt_limit(integrator, np.unique(eigenvalues.round(12)))
