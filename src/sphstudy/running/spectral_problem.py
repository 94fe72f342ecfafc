"""The Fourier pseudo-spectral method on the periodic box (``BoxSpectral``), a problem of the one
case driver (``moving_solver``'s module doc).
"""
import numpy as np

from ..methods import spectral, spectral_rules
from ..stepping.loops import Integration
from .moving_solver import BoxLattice, dt_limits


class BoxSpectral(BoxLattice):
    """The Fourier pseudo-spectral method on the n x n modes of the periodic box (``spectral``:
    integrating factor for diffusion, RK4 for advection), the periodic, smooth limit; its values
    at the nodes. dt: RK4's limit on the advection of the highest retained wave number."""

    def __init__(self, case, scene):
        super().__init__(case, scene)
        self.u0 = scene.initial(case, self.x0, self.y0)
        self.monotone = False
        self.arguments = scene.spectral_arguments(case)
        self.held = scene.held_temperature(case)
        self.limits = dt_limits({"cfl": spectral_rules.advective_limit(self.L, scene.speed(case), self.n)})
        self.accuracy = {}
        self.counts = {"n_particles": self.n**2, "n_interior": self.n**2, "n_ghosts": 0,
                      "neighbours_min": np.nan, "neighbours_max": np.nan, "neighbours_mean": np.nan,
                      "dt_limit_monaghan_cleary": np.nan}

    def warm_up(self, stepped):
        spectral.solve(*self.arguments, 8, [1.0], 1.0)

    def integrate(self, integrator, dt, out_steps, band, tolerance, progress):
        times = self.case.times
        solution = spectral.solve(*self.arguments, self.n, times, dt)
        amplitude = self.case.Ti - self.held
        # grid_values is indexed [i, j] (x, y): transposed to the lattice's numbering p = j n + i.
        states = np.array([self.held + amplitude * spectral.grid_values(solution, k, self.n).T.ravel()
                           for k in range(len(times))])
        excess = max(0.0, float(states.max()) - band[1], band[0] - float(states.min()))
        return Integration(states, 0, excess if np.isfinite(states).all() else np.inf)
