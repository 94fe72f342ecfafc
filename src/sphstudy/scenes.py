"""Scenes: the initial and boundary data of a benchmark, with its analytical solution.

A scene says what the walls do (here: held at a temperature, so ghosts are Dirichlet images),
where they are (``wall_distance``, for a smoothing length that varies near them) and gives the
exact field used to measure the error. A new scene is one class added to ``SCENES``.
"""
import numpy as np

from .analytic import plate_temperature
from .particles import dirichlet_ghosts


class Plate:
    """Square (or rectangular) plate at Ti with all four edges held at Tb (Rook et al. 2007, Problem 1).

    It verifies the solver because its exact solution is a converged series, it has the steepest
    gradients at the walls (testing the boundary treatment) and its smooth centre tests the kernel.
    """

    name = "plate"

    def initial(self, case, lat):
        """Ti on interior particles, Tb on the edges (degree_Celsius)."""
        T = lat.x * 0.0 + case.Ti
        T[lat.on_edge] = case.Tb
        return T

    def edge_temperature(self, case):
        return case.Tb

    def ghosts(self, case, lat, reach):
        return dirichlet_ghosts(lat, reach, case.Tb)

    def wall_distance(self, case, x, y):
        """Distance (cm) of the points (x, y) to the nearest of the four edges."""
        return np.minimum(np.minimum(x, case.L - x), np.minimum(y, case.H - y))

    def exact(self, case, x, y, t):
        """Analytical T at the points (x, y) at time t (s)."""
        return plate_temperature(x, y, t, case.L, case.H, case.alpha, case.Ti, case.Tb)


SCENES = {scene.name: scene for scene in (Plate(),)}
