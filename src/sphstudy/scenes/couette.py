"""Heat carried by plane Couette flow: a Gaussian spot at Ti over Tb, sheared between two plates at
y = 0 and y = gap that slide with the flow, u = (gamma (y - gap/2), 0), held at Tb; periodic in x.

It verifies what the fixed scenes cannot: material that moves. Its exact solution stays a Gaussian
(sheared and diffusing), so the error of advection and of diffusion on moving particles are both
measured, across the Peclet number Pe = gamma sigma0^2 / alpha.

Coordinates: y from the lower plate (the mid-plane at gap/2; ``c0y`` is measured from it), so the
lattice is that of the plates: dx = gap / (n - 1), rows j = 0 .. n - 1 (the walls are rows 0 and
n - 1), columns i = 0 .. Lx / dx - 1 (periodic, no duplicate column). The exact solution is the
unbounded one (``couette_exact``); the walls' term it neglects is bounded by its largest value on
the walls (the maximum principle), and a case where that exceeds WALL_TOLERANCE of Ti - Tb is
refused.
"""
import math
from dataclasses import dataclass

import numpy as np

from . import couette_exact
from ..sph.kernels import KERNELS
from ..common.parameters import CaseError, Number, declare
from .base import Motion, Scene, check_lattice_start, check_moving_integrator
from .plate import Plate

# The largest wall term of the unbounded exact solution, in units of Ti - Tb, a case may have: a
# tenth of the smallest error the study measures (about 1e-4 % of Ti - Tb).
WALL_TOLERANCE = 1e-7
# The spacing (s) of the output times when none are given: six to the reference case's strain 3.
OUTPUT_STEP = 0.5


@dataclass(frozen=True)
class ChannelParticles:
    """The moving particles of the channel: their motion, lattice labels and which evolve.

    Particle p = (j + m) nx + i starts at lattice site (i, j): rows j = 0 and n - 1 are the plates,
    held; m rows outside each plate (enough for a full kernel support) are held too and move rigidly
    with their plate; rows 1 .. n - 2 evolve and move with the flow, exactly."""

    motion: object  # a motion.flows.ShearMotion
    n: int
    nx: int
    dx: float
    row: np.ndarray  # lattice row j of each particle (-m .. n - 1 + m)
    column: np.ndarray  # lattice column i (0 .. nx - 1) at t = 0
    evolving: np.ndarray  # the particles of rows 1 .. n - 2, ascending

    @property
    def volume(self):
        return self.dx * self.dx

    @property
    def bottom(self):
        """The held particles of the lower plate (its row and those below it)."""
        return np.flatnonzero(self.row <= 0)

    @property
    def top(self):
        """The held particles of the upper plate (its row and those above it)."""
        return np.flatnonzero(self.row >= self.n - 1)


def channel_particles(gap, Lx, n, gamma, reach):
    """The particles of a channel of width ``gap`` and period ``Lx`` (cm), n rows wall to wall
    (dx = gap / (n - 1); Lx must be a whole number of dx), shear rate gamma (s^-1), with
    ceil(reach / dx) held rows outside each plate (reach 0: none). Their motion, compiled with
    numba, is imported here: planning reads the scene without it."""
    from ..motion.flows import ShearMotion
    dx = gap / (n - 1)
    nx = int(round(Lx / dx))
    if nx < 1 or abs(nx * dx - Lx) > 1e-9 * Lx:
        raise ValueError(f"Lx = {Lx} is not a whole number of dx = {dx}")
    m = int(math.ceil(reach / dx - 1e-9))
    row = np.repeat(np.arange(-m, n + m), nx)
    column = np.tile(np.arange(nx), n + 2 * m)
    y0 = row * dx
    u = gamma * (np.clip(y0, 0.0, gap) - 0.5 * gap)  # the rows outside move with their plate
    motion = ShearMotion(x0=column * dx, y0=y0, u=u, Lx=float(Lx))
    return ChannelParticles(motion=motion, n=n, nx=nx, dx=dx, row=row, column=column,
                            evolving=np.flatnonzero((row >= 1) & (row <= n - 2)))


class Couette(Scene):
    """Plane Couette flow between plates held at Tb, a Gaussian at Ti - Tb over Tb at t = 0."""

    name = "couette"
    title = "Heat carried by Couette flow"
    peclet_words = "Pe = gamma sigma0^2 / alpha"
    # u = (gamma (y - gap/2), 0) between plates at y = 0 and y = gap sliding with the flow; Ti is
    # the Gaussian's amplitude over Tb. The spot's width and centre are the cellular scene's too.
    parameters = {
        "Tb": Plate.parameters["Tb"],
        "gamma": declare(1.0, "s-1", "shear rate of the Couette flow (0: no flow)",
                         Number(0.0, 1e6, closed_below=True, closed_above=True), follows="Ti"),
        "sigma0": declare(1.0, "cm", "initial width of the Gaussian spot (couette, cellular)",
                          Number(1e-6, 1e6, closed_below=True, closed_above=True), follows="Ti"),
        "Lx": declare(20.0, "cm", "period of the Couette channel along x, a whole multiple of dx",
                      Number(1e-6, 1e6, closed_below=True, closed_above=True), follows="Ti"),
        "gap": declare(20.0, "cm", "distance between the Couette plates; dx = gap / (n - 1)",
                       Number(1e-6, 1e6, closed_below=True, closed_above=True), follows="Ti"),
        "c0x": declare(10.0, "cm", "initial centre of the Gaussian along x, in [0, Lx) (cellular: [0, L))",
                       Number(-1e6, 1e6, closed_below=True, closed_above=True), follows="Ti"),
        "c0y": declare(2.5, "cm", "initial centre of the Gaussian above the mid-plane, in (-gap/2, gap/2) "
                       "(cellular: its y, in [0, L))",
                       Number(-1e6, 1e6, closed_below=True, closed_above=True), follows="Ti"),
    }
    moving = True

    def defaults(self, case):
        """The Couette study's reference case: Pe = gamma sigma0^2 / alpha = 1000 to strain 3, RK4
        on particles, the grid schemes' SSP-RK3 on the grid (its names list these: ``Case.name``)."""
        return {"n": 81, "h_over_dx": 1.25, "alpha": 1e-3, "t_end": 3.0, "dt": "auto",
                "integrator": "ssp_rk3" if case.method == "fd" else "rk4"}

    def output_times(self, t_end):
        """Every OUTPUT_STEP s before t_end, and t_end."""
        return tuple(OUTPUT_STEP * k for k in range(1, math.ceil(t_end / OUTPUT_STEP))) + (float(t_end),)

    def extent(self, case):
        return case.Lx, case.gap

    def spacing(self, case):
        """dx = gap / (n - 1): n counts the rows from wall to wall, walls included."""
        return case.gap / (case.n - 1)

    def columns(self, case):
        """Columns of the periodic lattice, Lx / dx."""
        return int(round(case.Lx / case.dx))

    def particle_estimate(self, case):
        return case.n * self.columns(case)

    def check(self, case):
        columns = case.Lx / case.dx
        if abs(columns - round(columns)) > 1e-9 * columns or round(columns) < 5:
            raise CaseError(f"<<Lx>> = {case.Lx!r} cm: must be a whole multiple (>= 5) of dx = "
                            f"gap / (n - 1) = {case.dx!r} cm")
        support = KERNELS[case.kernel].support(case.h)
        if case.method == "sph" and case.Lx < 3.0 * support:
            lead = "h_over_dx" if case.Lx == case.default("Lx") else "Lx"  # the one the case changed
            raise CaseError(f"<<{lead}>> = {getattr(case, lead)!r}: the period Lx = {case.Lx!r} cm is "
                            f"shorter than 3 kernel supports, 3 x {support:g} cm (h = h_over_dx dx = "
                            f"{case.h:g} cm), which the periodic neighbour search needs across it; "
                            "lengthen Lx or lower h_over_dx")
        # The lattice resolves the Gaussian when its spectrum exp(-k^2 sigma0^2 / 2) is small at the
        # lattice's shortest wave (k = pi / dx): exp(-pi^2 / 2) = 0.7 % of its peak at sigma0 = dx.
        if case.sigma0 < case.dx:
            peak = math.exp(-0.5 * (math.pi * case.sigma0 / case.dx) ** 2)
            raise CaseError(f"<<sigma0>> = {case.sigma0!r} cm: narrower than the particle spacing dx = "
                            f"{case.dx!r} cm, so the lattice does not resolve the initial Gaussian: its "
                            f"spectrum at the lattice's shortest wave (2 dx) is {100 * peak:.3g} % of its "
                            "peak (0.7 % at sigma0 = dx), and a spot between particles goes unseen; "
                            "raise sigma0 or n")
        if not 0.0 <= case.c0x < case.Lx:
            raise CaseError(f"<<c0x>> = {case.c0x!r} cm: must lie in [0, Lx = {case.Lx!r} cm)")
        if not abs(case.c0y) < 0.5 * case.gap:
            raise CaseError(f"<<c0y>> = {case.c0y!r} cm: must lie between the plates, in "
                            f"(-gap/2, gap/2) = ({-0.5 * case.gap:g}, {0.5 * case.gap:g}) cm")
        check_lattice_start(case)
        check_moving_integrator(case)
        wall = couette_exact.wall_term(case.t_end, case.gamma, case.alpha, case.sigma0,
                                       self.centre_height(case), case.Lx, case.gap)
        if not wall <= WALL_TOLERANCE:
            raise CaseError(
                f"<<c0y>> = {case.c0y!r} cm: the Gaussian reaches the plates ({wall:.3g} of Ti - Tb "
                f"on a wall by t_end = {case.t_end!r} s, over {WALL_TOLERANCE:g}), where the exact "
                f"solution, which has no walls, no longer holds; move it from the walls, or lower "
                f"alpha or t_end")

    def particles(self, case, reach):
        """The moving particles (``channel_particles``) with ceil(reach / dx) held rows outside
        each plate (reach 0: none, the plates' rows end the kernel's support)."""
        return channel_particles(case.gap, case.Lx, case.n, case.gamma, reach)

    def patch(self, rows, columns, reach):
        """A channel of ``rows`` rows and ``columns`` columns of unit spacing sheared at unit rate
        (its strain is its time), with held rows outside the plates within ``reach``: the patch on
        which the frozen operators' spectra are taken."""
        return channel_particles(rows - 1.0, float(columns), rows, 1.0, reach)

    def centre_height(self, case):
        """y (cm, from the lower plate) of the Gaussian's centre."""
        return 0.5 * case.gap + case.c0y

    def shear_rate(self, case):
        """du/dy of the flow (s^-1): the strain grows as shear_rate * t."""
        return case.gamma

    def motion(self, case):
        """Rows that move rigidly, in closed form (``ShearMotion``), at the shear rate, periodic in x."""
        return Motion(carried=False, rigid_rows=True, rate=self.shear_rate(case), period=(case.Lx, math.inf))

    def velocity(self, case, y):
        """The flow's x velocity (cm s-1) at heights y (cm)."""
        return case.gamma * (np.asarray(y, dtype=float) - 0.5 * case.gap)

    def held_temperature(self, case):
        return case.Tb

    def exact(self, case, x, y, t):
        """T (degree_Celsius) of the unbounded solution, its periodic images in x summed."""
        shape = couette_exact.temperature(x, y, t, case.gamma, case.alpha, case.sigma0, 1.0, case.c0x,
                                          self.centre_height(case), case.Lx, case.gap)
        return case.Tb + (case.Ti - case.Tb) * shape

    def initial(self, case, x, y):
        """T at t = 0 at the points (x, y) (cm)."""
        return self.exact(case, x, y, 0.0)

    def shortest_time(self, case):
        return 0.0

    def slowest_rate(self, case):
        """The decay of the diffusion alone on the channel (s^-1), the slowest wall mode
        sin(pi y / gap): a moving scene has no fixed operator whose slowest mode it checks."""
        return -case.alpha * (math.pi / case.gap) ** 2

    def envelope(self, case, x, y):
        """The slowest wall mode at the points: the start of the stability analysis' search."""
        return np.sin(math.pi * np.asarray(y, dtype=float) / case.gap) + 0.0 * np.asarray(x, dtype=float)

    def peclet(self, case):
        """Pe = gamma sigma0^2 / alpha."""
        return couette_exact.peclet(case.gamma, case.sigma0, case.alpha)
