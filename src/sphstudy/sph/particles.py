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
    temperature (``held``), and the grid site of each (flat index into the (ny, nx) output grid
    of spacing dx on [0, L] x [0, H]; -1 for a particle off the grid, such as a disk's wall particles)."""

    x: np.ndarray  # (N,) cm
    y: np.ndarray  # (N,) cm
    nx: int
    ny: int
    dx: float  # cm
    L: float  # cm
    H: float  # cm
    held: np.ndarray  # (N,) bool: held at the wall temperature
    site: np.ndarray  # (N,) int64: flat grid index, or -1

    @property
    def volume(self):
        """Volume (area) of every particle, cm^2."""
        return self.dx * self.dx

    @property
    def interior(self):
        """Indices of the particles that evolve."""
        return np.flatnonzero(~self.held)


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
    held = (i == 0) | (i == n - 1) | (j == 0) | (j == ny - 1)
    x, y = i * dx, j * dx
    if jitter > 0:
        shift = np.random.default_rng(seed).uniform(-jitter, jitter, size=(2, int((~held).sum())))
        x[~held] += shift[0] * dx
        y[~held] += shift[1] * dx
    return Lattice(x=x, y=y, nx=n, ny=ny, dx=dx, L=L, H=H, held=held, site=np.arange(x.size))


@dataclass(frozen=True)
class Ghosts:
    """Mirror images: ghost g sits at (x[g], y[g]) and carries T_g = offset[g] + sign[g] * T[source[g]]."""

    x: np.ndarray
    y: np.ndarray
    source: np.ndarray  # (G,) index of the real particle imaged
    sign: np.ndarray  # (G,) e.g. -1 across a Dirichlet wall, +1 for its corner (two reflections)
    offset: np.ndarray  # (G,) degree_Celsius: e.g. 2 Tb across a Dirichlet wall, 0 for its corner

    @property
    def count(self):
        return self.source.size


@dataclass(frozen=True)
class Wall:
    """What one straight wall does: T_g = offset + sign T_j for the image, at distance 2 d from it
    across the wall, of a particle j at distance d > 0 (``image(d)`` gives (sign, offset) arrays),
    and whether the particles on it are ``held`` at a temperature (Dirichlet) rather than evolving."""

    kind: str
    held: bool
    sign: object  # d (cm, array) -> sign of each image
    offset: object  # d (cm, array) -> offset of each image, degree_Celsius

    def image(self, d):
        return np.broadcast_to(self.sign(d), d.shape), np.broadcast_to(self.offset(d), d.shape)


def dirichlet(Tb):
    """A wall held at Tb: T_g = 2 Tb - T_j, so the mean of a particle and its image is Tb on the wall."""
    return Wall("dirichlet", True, lambda d: -1.0, lambda d: 2.0 * Tb)


def insulated():
    """An insulated wall, dT/dn = 0: T_g = T_j, so the difference across the wall vanishes."""
    return Wall("insulated", False, lambda d: 1.0, lambda d: 0.0)


def convective(k, hc, T_inf):
    """A convective wall, -k dT/dn = hc (T - T_inf). With the wall value the mean (T_j + T_g) / 2 and
    the normal derivative the difference (T_g - T_j) / (2 d), both second order in d at the wall,
    the condition holds for T_g = [(k - hc d) T_j + 2 hc d T_inf] / (k + hc d) (docs/method.md)."""
    return Wall("convective", False, lambda d: (k - hc * d) / (k + hc * d),
                lambda d: 2.0 * hc * d * T_inf / (k + hc * d))


def wall_images(lat, reach, walls, five_point=False):
    """Ghosts across the walls x = 0, x = L, y = 0, y = H (``walls``: their four ``Wall`` rules, in
    that order): the image of every particle within ``reach`` of a wall (docs/method.md, "Ghost (virtual) particles"),
    and across two adjacent walls the corner image, the x-wall's rule applied to the y-wall's image.
    A particle on a wall is never imaged across that wall. ``five_point``: only the images the
    five-point stencil reaches, none across a held wall (its particles do not evolve) and no corner."""
    distance = [lat.x, lat.L - lat.x, lat.y, lat.H - lat.y]
    mirrored = [-lat.x, 2 * lat.L - lat.x, -lat.y, 2 * lat.H - lat.y]
    near = [(d > 0) & (d < reach) & (not five_point or not wall.held) for d, wall in zip(distance, walls)]
    images = [wall.image(d) for wall, d in zip(walls, distance)]  # (sign, offset) per wall
    xs, ys, sources, signs, offsets = [], [], [], [], []

    def add(mask, gx, gy, sign, offset):
        idx = np.flatnonzero(mask)
        xs.append(np.broadcast_to(gx, lat.x.shape)[idx])
        ys.append(np.broadcast_to(gy, lat.y.shape)[idx])
        sources.append(idx)
        signs.append(np.broadcast_to(sign, lat.x.shape)[idx])
        offsets.append(np.broadcast_to(offset, lat.x.shape)[idx])

    for w in range(4):
        gx, gy = (mirrored[w], lat.y) if w < 2 else (lat.x, mirrored[w])
        add(near[w], gx, gy, *images[w])
    for wx in () if five_point else (0, 1):
        for wy in (2, 3):
            (sign_x, offset_x), (sign_y, offset_y) = images[wx], images[wy]
            add(near[wx] & near[wy], mirrored[wx], mirrored[wy], sign_x * sign_y,
                offset_x + sign_x * offset_y)
    return Ghosts(
        x=np.concatenate(xs), y=np.concatenate(ys), source=np.concatenate(sources),
        sign=np.concatenate(signs).astype(float), offset=np.concatenate(offsets).astype(float),
    )


def no_ghosts():
    """The empty ghost set ("no-virtual" SPH)."""
    empty = np.zeros(0)
    return Ghosts(x=empty, y=empty, source=np.zeros(0, dtype=np.int64), sign=empty, offset=empty)
