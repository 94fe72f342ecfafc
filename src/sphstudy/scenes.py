"""Scenes: a benchmark's geometry, the kind of each wall, its initial data and its exact solution.

A scene says what the solver builds and nothing more: its particles (which are held at a wall
temperature), the ghosts its walls need (none where no wall needs them), the grid method's stencil,
the exact field the error is measured against, and where its walls are (``wall_distance``,
for a smoothing length that varies near them). The Case parameters a scene reads are listed in
its ``uses`` (the others must keep their defaults). A new scene is one entry in ``SCENES``; nothing
outside its entry names it. Light to import: numpy only (``import sphstudy.case`` reads ``SCENES``).
"""
import dataclasses

import numpy as np

from . import analytic, disk
from .particles import convective, dirichlet, insulated, lattice, wall_images

# The five-point stencil's reach: the four neighbours at dx and not the diagonals at 1.41 dx.
FIVE_POINT_REACH = 1.2


class Scene:
    """The interface every scene gives, with defaults for the common parts. Each scene also defines:
    ``extent`` (width, height of its output grid, cm), ``particle_estimate``, ``particles`` (a
    ``particles.Lattice``), ``ghosts`` (the images within a reach), ``fd`` (the grid reference's
    lattice, ghosts and pairs), ``held_temperature``, ``exact``, ``slowest_rate`` and ``envelope``
    (the continuum's slowest mode: the stability analysis' check and start), ``shortest_time`` (of
    the exact series) and ``wall_distance``."""

    name = ""
    uses = ()  # Case parameters this scene reads, beyond those every scene reads

    def initial(self, case, lat):
        """Ti on the evolving particles, the wall temperature on the held ones (degree_Celsius)."""
        T = np.full(lat.x.size, float(case.Ti))
        T[lat.on_edge] = self.held_temperature(case)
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


class Rectangle(Scene):
    """A plate [0, L] x [0, H] on the lattice, each of its four walls (x = 0, x = L, y = 0, y = H)
    a ``particles.Wall``; particles on a held wall are held, all others evolve."""

    def extent(self, case):
        return case.L, case.H

    def particle_estimate(self, case):
        return case.n * self.ny(case)

    def check(self, case):
        from .case import CaseError, setting
        from .laplacians import CONSERVATIVE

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
        return dataclasses.replace(lat, on_edge=held)

    def ghosts(self, case, lat, reach):
        return wall_images(lat, reach, self.walls(case))

    def fd(self, case):
        """(lattice, ghosts, pairs) of five-point FD: the lattice (FD takes no jitter), the images a
        free wall's particles need for their outer neighbour (the ghost-node rule of each wall), the
        pairs K = -alpha / dx^2 to each of the four neighbours (second order)."""
        from .neighbours import pairs_within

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


class Plate(Rectangle):
    """Square (or rectangular) plate at Ti with all four edges held at Tb (Rook et al. 2007, Problem 1).

    It verifies the solver because its exact solution is a converged series, it has the steepest
    gradients at the walls (testing the boundary treatment) and its smooth centre tests the kernel.
    """

    name = "plate"
    uses = ("L", "H", "Tb")

    def walls(self, case):
        return [dirichlet(case.Tb)] * 4

    def held_temperature(self, case):
        return case.Tb

    def exact(self, case, x, y, t):
        """Analytical T at the points (x, y) at time t (s)."""
        return analytic.plate_temperature(x, y, t, case.L, case.H, case.alpha, case.Ti, case.Tb)

    def slowest_rate(self, case):
        """The continuum's slowest eigenvalue (s^-1)."""
        return -case.alpha * np.pi**2 * (1 / case.L**2 + 1 / case.H**2)

    def envelope(self, case, x, y):
        """The continuum's slowest mode at the points."""
        return np.sin(np.pi * x / case.L) * np.sin(np.pi * y / case.H)

    def shortest_time(self, case):
        return analytic.shortest_time(max(case.L, case.H), case.alpha)


class ConvectivePlate(Rectangle):
    """Plate at Ti, edges x = 0 and y = 0 insulated, x = L and y = H convective to T_inf (Rook,
    Yildiz & Dost 2007, Problem 2): no particle is held; the walls act only through the images
    (without ghosts nothing imposes them, and every wall is insulated by the truncated sum)."""

    name = "convective_plate"
    uses = ("L", "H", "k", "hc", "T_inf")

    # Biot numbers hc L / k (and hc H / k) from 1e-6 to 1e6 span nearly insulated to nearly held
    # walls; beyond, the Robin roots sit within round-off of those limits' roots.
    BIOT_RANGE = (1e-6, 1e6)

    def check(self, case):
        from .case import CaseError

        super().check(case)
        for length in ("L", "H"):
            biot = case.hc * getattr(case, length) / case.k
            if not self.BIOT_RANGE[0] <= biot <= self.BIOT_RANGE[1]:
                raise CaseError(f"<<hc>> = {case.hc!r} W cm-2 K-1: the Biot number hc {length} / k = "
                                f"{biot:.3g} is outside [{self.BIOT_RANGE[0]:g}, {self.BIOT_RANGE[1]:g}]")

    def walls(self, case):
        robin = convective(case.k, case.hc, case.T_inf)
        return [insulated(), robin, insulated(), robin]

    def held_temperature(self, case):
        return case.T_inf  # no particle is held; the band's other end

    def exact(self, case, x, y, t):
        return analytic.convective_plate_temperature(x, y, t, case.L, case.H, case.alpha, case.Ti,
                                                     case.T_inf, case.k, case.hc)

    def _first_roots(self, case):
        return (analytic.robin_roots(case.hc * case.L / case.k, 1)[0],
                analytic.robin_roots(case.hc * case.H / case.k, 1)[0])

    def slowest_rate(self, case):
        bx, by = self._first_roots(case)
        return -case.alpha * ((bx / case.L) ** 2 + (by / case.H) ** 2)

    def envelope(self, case, x, y):
        bx, by = self._first_roots(case)
        return np.cos(bx * x / case.L) * np.cos(by * y / case.H)

    def shortest_time(self, case):
        return analytic.robin_shortest_time(max(case.L, case.H), case.alpha)


class Disk(Scene):
    """A disk of radius R centred at (R, R), at Ti inside, its circle held at Tb: a curved wall,
    which the lattice meets at arbitrary points. SPH: the lattice sites beyond dx/2 of the circle
    and wall particles on it (``disk.disk_particles``), ghosts mirrored through the circle; the grid
    reference: five-point FD with the Shortley-Weller rule at the circle (``disk``)."""

    name = "disk"
    uses = ("R", "Tb")
    # The first zero of J0: the slowest mode's wave number times R.
    FIRST_ZERO = 2.404825557695773

    def extent(self, case):
        return 2.0 * case.R, 2.0 * case.R

    def particle_estimate(self, case):
        across = case.R / case.dx
        return int(np.pi * across**2 + 2.0 * np.pi * across) + 1

    def check(self, case):
        from .case import CaseError
        from .kernels import KERNELS

        if case.jitter >= disk.GAP / np.sqrt(2.0):
            raise CaseError(f"<<jitter>> = {case.jitter!r}: on the disk must be below "
                            f"{disk.GAP / np.sqrt(2.0):.4f}, so that no shifted particle reaches the "
                            f"circle (the lattice sites nearest it are {disk.GAP:g} dx away)")
        reach = KERNELS[case.kernel].support(case.h_range[1])
        if case.method == "sph" and case.ghost and reach > case.R:
            raise CaseError(f"<<h_over_dx>> = {case.h_over_dx!r}: the kernel's support {reach:.4g} cm "
                            f"exceeds the disk radius R = {case.R!r} cm, and the images through the "
                            "circle are a near-wall rule; use a smaller h/dx or a larger n")

    def particles(self, case):
        return disk.disk_particles(case.R, case.n, case.jitter, case.seed)

    def ghosts(self, case, lat, reach):
        return disk.circle_ghosts(lat, case.R, reach, case.Tb)

    def fd(self, case):
        lat = disk.disk_grid(case.R, case.n)
        qi, pj, K, ghosts = disk.shortley_weller_pairs(lat, case.R, case.alpha, case.Tb)
        return lat, ghosts, (qi, pj, K)

    def held_temperature(self, case):
        return case.Tb

    def exact(self, case, x, y, t):
        return analytic.disk_temperature(x, y, t, case.R, case.R, case.R, case.alpha, case.Ti, case.Tb)

    def slowest_rate(self, case):
        return -case.alpha * (self.FIRST_ZERO / case.R) ** 2

    def envelope(self, case, x, y):
        from scipy.special import j0

        return j0(self.FIRST_ZERO * np.hypot(x - case.R, y - case.R) / case.R)

    def shortest_time(self, case):
        return analytic.disk_shortest_time(case.R, case.alpha)

    def wall_distance(self, case, x, y):
        return case.R - np.hypot(x - case.R, y - case.R)


SCENES = {scene.name: scene for scene in (Plate(), ConvectivePlate(), Disk())}
# Parameters some scene reads and another may not (``Scene.uses``).
SCENE_PARAMETERS = tuple(dict.fromkeys(name for scene in SCENES.values() for name in scene.uses))
