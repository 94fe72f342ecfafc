"""What every scene gives (``Scene``), and the rectangle that the plates share (``Rectangle``)."""
import dataclasses

import numpy as np

from ..stepping.integrators import INTEGRATORS
from ..sph.laplacians import CONSERVATIVE
from ..common.parameters import CaseError, Number, declare, setting
from ..sph.particles import lattice, wall_images
from ..stepping.timestep import default_times

# The five-point stencil's reach: the four neighbours at dx and not the diagonals at 1.41 dx.
FIVE_POINT_REACH = 1.2


@dataclasses.dataclass(frozen=True)
class Motion:
    """How a moving scene's material moves (``Scene.motion``); the solver picks its neighbour search
    from it, and the Laplacians only read positions (PySPH's split).

    carried: False: the positions are known in closed form (the ``motion`` of the scene's
      ``particles``); True: a velocity field moves them, and the integrator carries the positions
      with T;
    rigid_rows: the lattice's rows move rigidly (a shear flow), so one stencil per row replaces a
      neighbour list; else a list rebuilt when the particles have moved far enough;
    rate: bound on the relative speed of neighbours, |u_i - u_j| <= rate |x_i - x_j| (s^-1): the
      strain per unit time that bounds dt;
    period: (Lx, Ly), the periodic box (cm; inf: not periodic in that direction)."""

    carried: bool
    rigid_rows: bool
    rate: float
    period: tuple


class Scene:
    """The interface every scene gives, with defaults for the common parts. Each scene also defines:
    ``extent`` (width, height of its output grid, cm), ``particle_estimate``, ``particles`` (a
    ``particles.Lattice``), ``ghosts`` (the images within a reach), ``fd`` (the grid reference's
    lattice, ghosts and pairs), ``held_temperature``, ``exact``, ``slowest_rate`` and ``envelope``
    (the continuum's slowest mode: the stability analysis' check and start), ``shortest_time`` (of
    the exact series) and ``wall_distance``."""

    name = ""
    title = ""  # what the figures call it
    peclet_words = ""  # how its Peclet number is defined (a moving scene's)
    # The Case parameters this scene reads beyond those every scene reads: {name: declaration}
    # (``parameters.declare``; a parameter another scene declares too is that scene's declaration).
    parameters = {}
    moving = False  # whether its material moves (the solver then rebuilds as it goes)
    disorders = False  # whether its flow disorders the particles (remeshing and shifting apply)
    methods = ("sph", "fd")  # the spatial methods (operator.METHODS) that can solve it
    has_exact = True  # whether ``exact`` is a closed form (else a converged reference: reference.py)
    paper = False  # whether it is the benchmark the paper solved (Fig. 3 draws its h_opt)

    @property
    def uses(self):
        """The names of this scene's ``parameters`` (the other scenes' must keep their defaults)."""
        return tuple(self.parameters)

    def defaults(self, case):
        """This scene's own defaults ({parameter: value}; they may follow ``case.method`` and
        ``case.advection``, resolved first); the parameters it omits take their declared ones."""
        return {}

    def output_times(self, t_end):
        """Output times when none are given (s): the paper's 1, 4, 8 s before t_end, and t_end."""
        return default_times(t_end)

    def spacing(self, case):
        """Particle spacing dx (cm): the width over n - 1."""
        return self.extent(case)[0] / (case.n - 1)

    def initial(self, case, lat):
        """Ti on the evolving particles, the wall temperature on the held ones (degree_Celsius)."""
        T = np.full(lat.x.size, float(case.Ti))
        T[lat.held] = self.held_temperature(case)
        return T

    def band(self, case):
        """(low, high): the maximum principle's bounds, the initial and wall temperatures (degree_Celsius)."""
        values = (case.Ti, self.held_temperature(case))
        return min(values), max(values)

    def ny(self, case):
        """Rows of the output grid."""
        return int(round(self.extent(case)[1] / case.dx)) + 1

    def check(self, case):
        """Geometry checks beyond the parameters' own (raise ``case.CaseError``); none by default."""

    def motion(self, case):
        """How its material moves (a ``Motion``; None: it stays)."""
        return None


class Rectangle(Scene):
    """A plate [0, L] x [0, H] on the lattice, each of its four walls (x = 0, x = L, y = 0, y = H)
    a ``particles.Wall``; particles on a held wall are held, all others evolve."""

    # Lengths 10 nm to 10 km (and diffusivities 1e-8 to 1e8 cm2 s-1, case.py): inside them dx^2,
    # alpha / dx^2 and the kernel's 1 / h^3 stay far from floating-point underflow and overflow.
    parameters = {
        "L": declare(10.0, "cm", "plate length along x (cellular: the periodic box's side)",
                     Number(1e-6, 1e6, closed_below=True, closed_above=True), follows="times"),
        "H": declare(10.0, "cm", "plate height along y, a whole multiple of dx",
                     Number(1e-6, 1e6, closed_below=True, closed_above=True), follows="times"),
    }

    def extent(self, case):
        return case.L, case.H

    def particle_estimate(self, case):
        return case.n * self.ny(case)

    def check(self, case):
        rows = case.H / case.dx
        if abs(rows - round(rows)) > 1e-9 * rows or round(rows) < 2:
            raise CaseError(
                f"<<H>> = {case.H!r} cm: must be a whole multiple (>= 2) of dx = L/(n-1) = {case.dx!r} cm")
        free = [wall.kind for wall in self.walls(case) if not wall.held]
        if free and not case.ghost and case.laplacian not in CONSERVATIVE:
            raise CaseError(f"<<ghost>> = {case.ghost!r} with {setting('laplacian', case.laplacian)}: "
                            f"nothing would impose this scene's {', '.join(sorted(set(free)))} walls "
                            "(the Laplacian is not conservative, so its truncated sum is not even an "
                            "insulated wall); "
                            f"use {setting('ghost', True)} or laplacian {', '.join(CONSERVATIVE)}")

    def particles(self, case):
        lat = lattice(case.L, case.H, case.n, case.jitter, case.seed)
        walls = self.walls(case)
        at = [lat.x == 0.0, lat.x == lat.L, lat.y == 0.0, lat.y == lat.H]
        held = np.zeros(lat.x.size, dtype=bool)
        for on_wall, wall in zip(at, walls):
            held |= on_wall & wall.held
        return dataclasses.replace(lat, held=held)

    def ghosts(self, case, lat, reach):
        return wall_images(lat, reach, self.walls(case))

    def fd(self, case):
        """(lattice, ghosts, pairs) of five-point FD: the lattice (FD takes no jitter), the images a
        free wall's particles need for their outer neighbour (the ghost-node rule of each wall), the
        pairs K = -alpha / dx^2 to each of the four neighbours (second order). The neighbour search,
        compiled with numba, is imported here: planning reads the scenes without it."""
        from ..sph.neighbours import pairs_within
        lat = self.particles(case)
        reach = FIVE_POINT_REACH * lat.dx
        ghosts = wall_images(lat, reach, self.walls(case), five_point=True)
        rows = lat.interior
        qi, pj = pairs_within(lat.x[rows], lat.y[rows], np.concatenate([lat.x, ghosts.x]),
                              np.concatenate([lat.y, ghosts.y]), reach)
        return lat, ghosts, (qi, pj, np.full(qi.size, -case.alpha / lat.dx**2))

    def wall_distance(self, case, x, y):
        """Distance (cm) of the points to the nearest wall."""
        return np.minimum(np.minimum(x, case.L - x), np.minimum(y, case.H - y))


def check_moving_integrator(case):
    """A moving scene's integrator (raise ``CaseError``): a Runge-Kutta scheme, each stage at its own
    positions; SSP-RK3 for a grid's advection scheme, whose CFL limit (and MUSCL's TVD property)
    is SSP-RK3's; RK4 for the spectral method (its integrating-factor RK4)."""
    if INTEGRATORS[case.integrator].tableau is None:
        driven = ", ".join(name for name, record in INTEGRATORS.items() if record.tableau is not None)
        raise CaseError(f"<<integrator>> = {case.integrator!r}: a moving scene steps with a "
                        f"Runge-Kutta scheme, each stage at its own positions; choose one of {driven}")
    why = {"fd": "the schemes' CFL limits (and MUSCL's TVD property) are those of ssp_rk3",
           "spectral": "its integrating factor's step is RK4's"}
    needed = {"fd": None if case.advection == "comoving" else "ssp_rk3", "spectral": "rk4"}.get(case.method)
    if needed is not None and case.integrator != needed:
        scheme = "advection" if case.method == "fd" else "method"
        raise CaseError(f"<<integrator>> = {case.integrator!r} with <<{scheme}={getattr(case, scheme)}>>: "
                        f"{why[case.method]}; use <<integrator={needed}>>")


def check_lattice_start(case):
    """A moving scene starts its particles on the lattice with one h (raise ``CaseError`` for a
    jitter or a smoothing length varying towards walls)."""
    if case.jitter != 0.0 or case.h_wall_ratio != 1.0:
        name = "jitter" if case.jitter != 0.0 else "h_wall_ratio"
        raise CaseError(f"<<{name}>> = {getattr(case, name)!r}: the moving scene starts its "
                        f"particles on the lattice with one h; leave {name} at its default")
