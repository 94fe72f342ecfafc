"""Heat wound up by a cellular flow: a Gaussian spot at Ti over Tb in the steady Taylor-Green flow
of stream function psi = (U0 L / 2 pi) sin(2 pi x / L) sin(2 pi y / L) on the box [0, L)^2,
periodic in x and y (no walls, no ghosts): four counter-rotating cells, each turning fastest at its
centre (at U0 2 pi / L, a period of L / U0) and ever slower towards its edges.

It verifies what the Couette channel cannot: a flow no grid can follow. Its differential rotation
winds the spot into a spiral and stretches the particles at the cells' corners (exponentially, at
the rate U0 2 pi / L), so Lagrangian particles lose their lattice, as they would in any nonlinear
flow. No closed form exists; the reference is a converged Fourier pseudo-spectral solution
(``reference``), summed at each particle's own position.

Coordinates: x, y in [0, L); n particles (grid nodes) along each side, dx = L / n, at i dx and
j dx (i, j = 0 .. n - 1), particle p = j n + i. ``c0x``, ``c0y`` are the spot's centre in the box.
"""
import math

import numpy as np

from ..common.parameters import CaseError, Number, declare, setting
from .base import Motion, Rectangle, Scene, check_lattice_start, check_moving_integrator
from .couette import Couette
from .plate import Plate

# The scene's output times (s) before t_end when none are given: the spot a quarter, half and one
# turn of the cell's centre on (at the defaults, L / U0 = 20 s a turn).
OUTPUT_TIMES = (5.0, 10.0, 20.0)
# The spot's width must span this many particle spacings for n particles to resolve it: at
# sigma0 = dx a Gaussian is sampled at its half width already (and below it, no particle may see it).
SPACINGS_PER_WIDTH = 1.0


class Cellular(Scene):
    """The periodic box of the Taylor-Green cellular flow, a Gaussian spot at t = 0."""

    name = "cellular"
    title = "Heat wound up by a cellular flow"
    peclet_words = "Pe = U0 sigma0 / alpha"
    # The box's side is the plate's length, the spot's width and centre the Couette spot's; U0
    # follows the common parameters added before it (allow_large), where file names have it.
    parameters = {"L": Rectangle.parameters["L"], "Tb": Plate.parameters["Tb"],
                  **{name: Couette.parameters[name] for name in ("sigma0", "c0x", "c0y")},
                  "U0": declare(1.0, "cm s-1", "largest speed of the cellular flow (0: no flow)",
                                Number(0.0, 1e6, closed_below=True, closed_above=True),
                                follows="allow_large")}
    moving = True
    disorders = True
    methods = ("sph", "fd", "spectral")
    has_exact = False

    def defaults(self, case):
        """The scene's reference case: Pe = U0 sigma0 / alpha = 1000, one turn of the cell's
        centre, RK4 on particles, the grid schemes' SSP-RK3 on the grid."""
        return {"n": 64, "L": 20.0, "alpha": 1e-3, "t_end": 20.0, "sigma0": 1.0, "c0x": 5.0, "c0y": 7.5,
                "ghost": False, "h_over_dx": 1.25, "dt": "auto",
                "integrator": "ssp_rk3" if case.method == "fd" else "rk4"}

    def output_times(self, t_end):
        return tuple(t for t in OUTPUT_TIMES if t < t_end) + (float(t_end),)

    def extent(self, case):
        return case.L, case.L

    def spacing(self, case):
        """dx = L / n: the box is periodic, so no node repeats at x = L."""
        return case.L / case.n

    def columns(self, case):
        return case.n

    def ny(self, case):
        return case.n

    def particle_estimate(self, case):
        return case.n * case.n

    def check(self, case):
        if case.ghost:
            raise CaseError(f"<<ghost>> = {case.ghost!r}: the cellular box is periodic and has no walls "
                            f"to image; set {setting('ghost', False)}")
        check_lattice_start(case)
        for name in ("c0x", "c0y"):
            if not 0.0 <= getattr(case, name) < case.L:
                raise CaseError(f"<<{name}>> = {getattr(case, name)!r} cm: must lie in the box [0, L = {case.L!r} cm)")
        if case.sigma0 < SPACINGS_PER_WIDTH * case.dx:
            raise CaseError(f"<<sigma0>> = {case.sigma0!r} cm: below the particle spacing dx = L / n = "
                            f"{case.dx:.4g} cm the spot is not resolved (no particle may see it); "
                            f"take n >= {math.ceil(case.L / case.sigma0)} or a wider spot")
        check_moving_integrator(case)
        if case.method == "fd" and case.advection == "comoving":
            raise CaseError(f"<<advection>> = {case.advection!r}: a grid moving with the cellular flow "
                            "would tangle; choose muscl or weno5")

    # The parameters of its physics beyond alpha and the times: what its reference depends on.
    physics = ("L", "U0", "sigma0", "c0x", "c0y")

    def spectral_arguments(self, case):
        """(L, U0, alpha, sigma0, c0x, c0y): the unit spot's spectral problem (``spectral.solve``)."""
        return case.L, case.U0, case.alpha, case.sigma0, case.c0x, case.c0y

    def box(self, case):
        """The box's side L (cm): periodic in x and y."""
        return case.L

    def speed(self, case):
        """The flow's largest speed U0 (cm s-1)."""
        return case.U0

    def velocity(self, case, x, y):
        """(u, v) of the flow (cm s-1) at the points (cm): u = d psi / dy, v = -d psi / dx."""
        k = 2.0 * math.pi / case.L
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        return (case.U0 * np.sin(k * x) * np.cos(k * y), -case.U0 * np.cos(k * x) * np.sin(k * y))

    def stream_function(self, case, x, y):
        """psi (cm2 s-1) at the points (cm)."""
        k = 2.0 * math.pi / case.L
        return case.U0 / k * np.sin(k * np.asarray(x, dtype=float)) * np.sin(k * np.asarray(y, dtype=float))

    def shear_rate(self, case):
        """The flow's largest velocity gradient (s^-1), U0 2 pi / L: the cells' rotation at their
        centres and the stretching at their corners."""
        return case.U0 * 2.0 * math.pi / case.L

    def motion(self, case):
        """Particles the Taylor-Green velocity carries (their positions integrated), the largest
        velocity gradient bounding their relative speed, the periodic box."""
        return Motion(carried=True, rigid_rows=False, rate=self.shear_rate(case), period=(case.L, case.L))

    def held_temperature(self, case):
        """The background Tb (no particle is held: the box has no walls)."""
        return case.Tb

    def spot(self, case, x, y, sigma2=None):
        """The periodic Gaussian of unit amplitude and variance sigma2 (default sigma0^2) centred at
        c0, its images within 8 widths summed (the rest are below 1e-14)."""
        sigma2 = case.sigma0**2 if sigma2 is None else sigma2
        images = int(math.ceil(8.0 * math.sqrt(sigma2) / case.L))
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        total = np.zeros(np.broadcast(x, y).shape)
        for a in range(-images, images + 1):
            gx = np.exp(-((x - case.c0x - a * case.L) ** 2) / (2.0 * sigma2))
            for b in range(-images, images + 1):
                total += gx * np.exp(-((y - case.c0y - b * case.L) ** 2) / (2.0 * sigma2))
        return total

    def initial(self, case, x, y):
        """T at t = 0 at the points (x, y) (cm): Tb + (Ti - Tb) times the spot."""
        return case.Tb + (case.Ti - case.Tb) * self.spot(case, x, y)

    def shortest_time(self, case):
        return 0.0

    def slowest_rate(self, case):
        """The decay of the box's slowest periodic mode under diffusion alone (s^-1)."""
        return -case.alpha * (2.0 * math.pi / case.L) ** 2

    def peclet(self, case):
        """Pe = U0 sigma0 / alpha."""
        return case.U0 * case.sigma0 / case.alpha
