"""The plate cooling from one sine mode: the paper's plate (walls held at Tb), starting from
T = Tb + (Ti - Tb) sin(pi x / L) sin(pi y / H) instead of Ti everywhere.

It verifies the solver on a smooth field: the initial field is the continuum's slowest mode, so the
exact solution is that mode decaying, T = Tb + (Ti - Tb) exp(-alpha pi^2 (1/L^2 + 1/H^2) t)
sin(pi x / L) sin(pi y / H), with no series to sum and no jump at the walls at t = 0.
"""
import numpy as np

from sphstudy.scenes.plate import Plate


class SinePlate(Plate):
    """The plate of the paper, its initial field one sine mode (a user's own scene)."""

    name = "sine_plate"
    title = "The plate cooling from one sine mode"
    paper = False  # not the paper's benchmark: its figures draw no h_opt = 1.28

    def initial(self, case, lat):
        """The exact field at t = 0: Tb on the walls (where the mode is 0), the mode inside."""
        return self.exact(case, lat.x, lat.y, 0.0)

    def exact(self, case, x, y, t):
        """Tb + (Ti - Tb) exp(lambda t) sin(pi x / L) sin(pi y / H), lambda the slowest rate (s^-1)."""
        decay = np.exp(self.slowest_rate(case) * t)
        return case.Tb + (case.Ti - case.Tb) * decay * self.envelope(case, np.asarray(x), np.asarray(y))

    def shortest_time(self, case):
        """The closed form holds at every t >= 0 (no series to sum)."""
        return 0.0
