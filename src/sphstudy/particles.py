"""Particle layout: the lattice with its edge particles, and the ghost (virtual) particles.

Particles never move, so everything here is computed once per case. On the lattice the ordering is
row-major with x fastest: particle p = j * nx + i sits at (i * dx, j * dx), so a field reshapes to
(ny, nx) = (y, x). A scene may drop sites or add particles off the grid; ``site`` says where each
particle's values go on the (ny, nx) grid of the output files.
"""
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Lattice:
    """Real particles: positions (cm), volume dx^2 each, which of them are held at the wall
    temperature (``on_edge``), and the grid site of each (flat index into the (ny, nx) output grid
    of spacing dx on [0, L] x [0, H]; -1 for a particle off the grid, such as a disk's wall particles)."""

    x: np.ndarray  # (N,) cm
    y: np.ndarray  # (N,) cm
    nx: int
    ny: int
    dx: float  # cm
    L: float  # cm
    H: float  # cm
    on_edge: np.ndarray  # (N,) bool: held at the wall temperature
    site: np.ndarray  # (N,) int64: flat grid index, or -1

    @property
    def volume(self):
        """Volume (area) of every particle, cm^2."""
        return self.dx * self.dx

    @property
    def interior(self):
        """Indices of the particles that evolve."""
        return np.flatnonzero(~self.on_edge)


def lattice(L, H, n, jitter=0.0, seed=0):
    """The n x (H/dx + 1) lattice on [0, L] x [0, H] with dx = L / (n - 1), edges included.

    With jitter > 0 every interior particle is moved by independent uniform shifts in
    [-jitter dx, jitter dx] along x and y (generator seeded with ``seed``); edge particles stay on
    the walls and every volume stays dx^2.
    """
    dx = L / (n - 1)
    ny = int(round(H / dx)) + 1
    i, j = np.meshgrid(np.arange(n), np.arange(ny))
    i, j = i.ravel(), j.ravel()
    on_edge = (i == 0) | (i == n - 1) | (j == 0) | (j == ny - 1)
    x, y = i * dx, j * dx
    if jitter > 0:
        shift = np.random.default_rng(seed).uniform(-jitter, jitter, size=(2, int((~on_edge).sum())))
        x[~on_edge] += shift[0] * dx
        y[~on_edge] += shift[1] * dx
    return Lattice(x=x, y=y, nx=n, ny=ny, dx=dx, L=L, H=H, on_edge=on_edge, site=np.arange(x.size))


@dataclass(frozen=True)
class Ghosts:
    """Mirror images: ghost g sits at (x[g], y[g]) and carries T_g = offset[g] + sign[g] * T[source[g]]."""

    x: np.ndarray
    y: np.ndarray
    source: np.ndarray  # (G,) index of the real particle imaged
    sign: np.ndarray  # (G,) -1 for one reflection, +1 for a corner (two reflections)
    offset: np.ndarray  # (G,) degree_Celsius: 2 Tb for one reflection, 0 for a corner

    @property
    def count(self):
        return self.source.size


def dirichlet_ghosts(lat, reach, Tb):
    """Ghosts for walls held at Tb (SPEC "Ghost particles"): images of real particles within reach.

    Across one wall T_g = 2 Tb - T_j; across two adjacent walls (the corner image) the rule is
    applied twice, T_g = T_j. A particle on a wall is never imaged across that wall.
    """
    # Distance of every particle to each wall and the coordinate of its mirror across it.
    walls = [  # (distance, axis, mirrored coordinate)
        (lat.x, "x", -lat.x),
        (lat.L - lat.x, "x", 2 * lat.L - lat.x),
        (lat.y, "y", -lat.y),
        (lat.H - lat.y, "y", 2 * lat.H - lat.y),
    ]
    near = [(d > 0) & (d < reach) for d, _, _ in walls]
    xs, ys, sources, signs, offsets = [], [], [], [], []

    def add(mask, gx, gy, sign, offset):
        idx = np.flatnonzero(mask)
        xs.append(np.broadcast_to(gx, lat.x.shape)[idx])
        ys.append(np.broadcast_to(gy, lat.y.shape)[idx])
        sources.append(idx)
        signs.append(np.full(idx.size, sign))
        offsets.append(np.full(idx.size, offset))

    for w, (_, axis, mirrored) in enumerate(walls):
        gx, gy = (mirrored, lat.y) if axis == "x" else (lat.x, mirrored)
        add(near[w], gx, gy, -1.0, 2.0 * Tb)
    for wx in (0, 1):  # corner images: one x-wall and one y-wall
        for wy in (2, 3):
            add(near[wx] & near[wy], walls[wx][2], walls[wy][2], 1.0, 0.0)
    return Ghosts(
        x=np.concatenate(xs), y=np.concatenate(ys), source=np.concatenate(sources),
        sign=np.concatenate(signs), offset=np.concatenate(offsets),
    )


def no_ghosts():
    """The empty ghost set ("no-virtual" SPH)."""
    empty = np.zeros(0)
    return Ghosts(x=empty, y=empty, source=np.zeros(0, dtype=np.int64), sign=empty, offset=empty)
