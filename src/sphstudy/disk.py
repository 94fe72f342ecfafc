"""The disk: particles, curved-wall ghosts and the Shortley-Weller finite-difference reference.

A disk of radius R centred at (R, R) inside the bounding box [0, 2R]^2, its wall (the circle) held
at Tb. The output grid is the (n, n) grid of spacing dx = 2R / (n - 1) on the box; every particle
that sits on a grid site carries its flat index j * n + i in ``Lattice.site``, so SPH and the
finite-difference reference are compared site by site.

Grid sites are classified in integers: with m = n - 1, a = 2i - m and b = 2j - m the site (i, j)
is at distance r = (dx/2) sqrt(a^2 + b^2) from the centre and R = (dx/2) m, so "inside", "on the
circle" and "farther than half a spacing from it" are exact integer comparisons of s = a^2 + b^2
(no tolerance, no round-off deciding a site's fate). A site strictly inside has m^2 - s >= 1, so it
is at least dx / (4 (n - 1)) from the circle.

Two particle sets, because the methods need different things (docs/method.md, "The disk"):
- ``disk_particles`` (SPH): the grid sites farther than GAP dx inside the circle, plus wall
  particles on the circle held at Tb.
- ``disk_grid`` (finite differences): every grid site strictly inside the circle, no wall
  particles; the circle enters through the Shortley-Weller arms (``shortley_weller_pairs``).
"""
import numpy as np

from .particles import Ghosts, Lattice

# SPH drops the grid sites within GAP dx of the circle. With GAP = 1/2 an interior particle is at
# least dx/2 from every wall particle (never almost on top of one), and the cells of the two sets
# meet without a hole or an overlap to first order: the interior sites tile the disk of radius
# R - dx/2, the wall particles (spacing ~dx along the circle, volume dx^2) the ring R +- dx/2.
# (A site never sits at exactly R - dx/2: m - 1 and sqrt(s) would need s = (m - 1)^2, but s has
# the parity of 2 m^2 modulo 4, which (m - 1)^2 never has.)
GAP = 0.5


def _grid(R, n):
    """Site indices (i, j), the integers (a, b, m) of the module doc, and dx."""
    if n < 3:
        raise ValueError(f"the disk needs n >= 3 grid sites across, got {n}")
    m = n - 1
    dx = 2.0 * R / m
    j, i = np.divmod(np.arange(n * n, dtype=np.int64), n)
    return i, j, 2 * i - m, 2 * j - m, m, dx


def disk_particles(R, n, jitter=0.0, seed=0):
    """SPH particles of the disk: interior grid sites and M wall particles on the circle.

    Interior particles: the grid sites (i dx, j dx), dx = 2R / (n - 1), farther than GAP dx = dx/2
    inside the circle (R - r > dx/2; why 1/2: the comment on GAP); on_edge False, site j * n + i,
    row-major with x fastest. Wall particles, after them: M = round(2 pi R / dx) at angles
    2 pi k / M on the circle, on_edge True (held at Tb), site -1 (off the grid).

    With jitter > 0 every interior particle moves by independent uniform shifts in
    [-jitter dx, jitter dx] along x and y, drawn as ``particles.lattice`` draws them
    (np.random.default_rng(seed).uniform(-jitter, jitter, size=(2, count))); the wall particles
    stay on the circle. A shift moves a particle by at most sqrt(2) jitter dx, so jitter must be
    below GAP / sqrt(2) = 0.354 to keep every particle strictly inside (ValueError otherwise);
    then each stays more than (GAP - sqrt(2) jitter) dx from the circle.

    Every volume is dx^2 (``Lattice.volume`` is one scalar). That is the true area of an interior
    particle's cell, but not of a wall particle's: its share of the disk is the inner half of the
    ring R +- dx/2, about dx^2 / 2, and with spacing 2 pi R / M its ring cell is only
    approximately dx^2. The kernel sums take dx^2 for all.
    """
    if not 0.0 <= jitter < GAP / np.sqrt(2.0):
        raise ValueError(f"jitter {jitter} would let a disk particle reach the circle: it must be in "
                         f"[0, {GAP / np.sqrt(2.0):.4f}) (GAP / sqrt(2), a shift reaching sqrt(2) jitter dx)")
    i, j, a, b, m, dx = _grid(R, n)
    inside = a * a + b * b < (m - 2 * GAP) ** 2  # sqrt(s) < m - 2 GAP, i.e. R - r > GAP dx
    sites = np.flatnonzero(inside)
    x, y = i[sites] * dx, j[sites] * dx
    if jitter > 0:
        shift = np.random.default_rng(seed).uniform(-jitter, jitter, size=(2, sites.size))
        x = x + shift[0] * dx
        y = y + shift[1] * dx
    M = int(round(2.0 * np.pi * R / dx))
    angle = 2.0 * np.pi * np.arange(M) / M
    return Lattice(
        x=np.concatenate([x, R + R * np.cos(angle)]), y=np.concatenate([y, R + R * np.sin(angle)]),
        nx=n, ny=n, dx=dx, L=2.0 * R, H=2.0 * R,
        on_edge=np.concatenate([np.zeros(sites.size, bool), np.ones(M, bool)]),
        site=np.concatenate([sites, np.full(M, -1, np.int64)]),
    )


def circle_ghosts(lat, R, reach, Tb):
    """Images through the circle of every evolving particle closer than ``reach`` to it.

    A particle at distance r from the centre (R - r < reach) gets an image on its own ray at radius
    2R - r, carrying T_g = 2 Tb - T (sign -1, offset 2 Tb). Wall particles are never imaged.

    The image is the particle's mirror across the circle's tangent at the foot of its normal, and
    the midpoint of the two is that foot, on the circle: for a field linear in the wall-normal
    distance the mean of T and T_g at the wall is Tb, as for the plate's flat walls (a first-order
    rule in the distance). On the curved wall the position is exact only to first order in
    curvature x distance: the image that maps the Dirichlet problem exactly for harmonic fields
    (the Schwarz / Kelvin reflection) sits at R^2 / r = (2R - r) + (R - r)^2 / r, so ours is off by
    a fraction (R - r) / r of the wall distance. Images keep volume dx^2, while the ring they stand
    for is stretched tangentially by (2R - r) / r (the same order).

    ``reach`` must not exceed R (ValueError): beyond it the particle at the centre would need an
    image, and it has no ray.
    """
    if reach > R:
        raise ValueError(f"ghost reach {reach} exceeds the disk radius {R}: the image rule is a "
                         "near-wall rule, and a particle at the centre has no ray to mirror along")
    u, v = lat.x - R, lat.y - R
    r = np.hypot(u, v)
    imaged = np.flatnonzero(~lat.on_edge & (R - r < reach))
    stretch = (2.0 * R - r[imaged]) / r[imaged]
    return Ghosts(
        x=R + u[imaged] * stretch, y=R + v[imaged] * stretch, source=imaged,
        sign=np.full(imaged.size, -1.0), offset=np.full(imaged.size, 2.0 * Tb),
    )


def disk_grid(R, n):
    """The finite-difference particles: every grid site strictly inside the circle, no wall particles.

    Sites exactly on the circle (the four axis points for odd n, and any (a, b, m) Pythagorean
    triple, e.g. 6-8-10 at n = 21) are boundary nodes at the wall value, not unknowns; every kept
    site is at least dx / (4 (n - 1)) from the circle (module doc), so no Shortley-Weller arm is
    shorter than 1 / (4 (n - 1)) of dx and no tolerance is needed to guard tiny arms.

    Why not ``disk_particles``: it drops the sites within dx/2 of the circle, which the five-point
    stencil needs (the crossing would then not be the nearest point beyond a site), and its wall
    particles are not where the stencil's arms meet the circle. So FD evolves a superset of SPH's
    interior sites, the same grid indices (``site``): the errors compare on SPH's sites, and FD also
    fills the band within dx/2 of the circle. Fields: nx = ny = n, dx, L = H = 2R, on_edge all
    False (the wall enters through ``shortley_weller_pairs``' ghosts), volume dx^2.
    """
    i, j, a, b, m, dx = _grid(R, n)
    sites = np.flatnonzero(a * a + b * b < m * m)
    return Lattice(x=i[sites] * dx, y=j[sites] * dx, nx=n, ny=n, dx=dx, L=2.0 * R, H=2.0 * R,
                   on_edge=np.zeros(sites.size, bool), site=sites)


def shortley_weller_pairs(lat, R, alpha, Tb, wall_value=None):
    """Shortley-Weller five-point pairs on ``disk_grid(R, n)``: (qi, pj, K, ghosts) for ``operator.fold``.

    Along x at site P, with the east arm ending at the neighbour site (theta_e = 1) or, when that
    site is not inside, at the circle theta_e dx away (0 < theta_e <= 1), and the west arm alike:

        u_xx ~ 2 [(u_E - u_P) / theta_e + (u_W - u_P) / theta_w] / ((theta_e + theta_w) dx^2),

    the same along y; exact on quadratics, a local truncation error O(dx) at sites with unequal
    arms and O(dx^2) elsewhere, a global error O(dx^2) (Shortley & Weller 1938; docs/method.md).
    In the pair form f_q = sum_p K_qp (T_q - T_p) each arm p gets

        K_qp = -2 alpha / (theta_p (theta_e + theta_w) dx^2)   (theta's of p's axis),

    so -alpha / dx^2 with both arms whole: the plate's five-point weights. The far end of a cut arm
    is a ghost at the crossing with sign 0 and offset the wall value there (source: q itself, which
    the zero sign ignores), so ``operator.fold`` and ``operator.restrict`` build A and b unchanged.
    K_qp != K_pq next to the circle: the operator is not symmetric.

    ``lat`` must be ``disk_grid(R, n)`` (or hold its sites on the unjittered grid, with every site
    strictly inside the circle that some arm meets): ValueError otherwise. ``wall_value(x, y)``
    gives the wall temperature at the crossings (vectorised); default the constant Tb.
    """
    n, dx = lat.nx, lat.dx
    m = n - 1
    if lat.on_edge.any() or (lat.site < 0).any():
        raise ValueError("Shortley-Weller runs on grid sites only (disk_grid), without wall particles")
    j, i = np.divmod(lat.site, n)
    if not (np.allclose(lat.x, i * dx, rtol=0, atol=1e-12 * dx * n)
            and np.allclose(lat.y, j * dx, rtol=0, atol=1e-12 * dx * n)):
        raise ValueError("Shortley-Weller needs the particles on their grid sites (no jitter)")
    a, b = 2 * i - m, 2 * j - m
    s = a * a + b * b
    if (s >= m * m).any():
        raise ValueError("a particle is not strictly inside the circle")
    index = np.full(n * n, -1, np.int64)
    index[lat.site] = np.arange(lat.site.size)
    q_all = np.arange(lat.site.size)
    qs, ps, Ks = [], [], []
    ghost_x, ghost_y, ghost_q = [], [], []
    for along, across, di, dj in ((a, b, 1, 0), (b, a, 0, 1)):  # x arms, then y arms
        # Reach of the circle from P along +- the axis, in units of dx: with (R^2 - r^2) =
        # (m^2 - s) (dx/2)^2 and the chord's half-length sqrt(m^2 - across^2) dx/2, the crossing
        # is (R^2 - r^2) / (half chord +- along), written without cancellation.
        chord = np.sqrt((m * m - across * across).astype(float))
        thetas, neighbours = [], []
        for sense in (1, -1):
            ni, nj = i + sense * di, j + sense * dj
            nb = index[nj * n + ni]  # kept sites are strictly inside, so ni, nj stay on the grid
            inside = (2 * ni - m) ** 2 + (2 * nj - m) ** 2 < m * m
            if (inside & (nb < 0)).any():
                raise ValueError("the lattice lacks a grid site strictly inside the circle: "
                                 "Shortley-Weller needs disk_grid's sites")
            theta = np.where(nb >= 0, 1.0, (m * m - s) / (2.0 * (chord + sense * along)))
            thetas.append(theta)
            neighbours.append(nb)
        total = thetas[0] + thetas[1]
        for sense, theta, nb in zip((1, -1), thetas, neighbours):
            K = -2.0 * alpha / (theta * total * dx * dx)
            real = nb >= 0
            qs += [q_all[real], q_all[~real]]
            ps += [nb[real], lat.site.size + sum(g.size for g in ghost_q) + np.arange((~real).sum())]
            Ks += [K[real], K[~real]]
            cut = ~real
            ghost_x.append(lat.x[cut] + sense * di * theta[cut] * dx)
            ghost_y.append(lat.y[cut] + sense * dj * theta[cut] * dx)
            ghost_q.append(q_all[cut])
    qi, pj, K = np.concatenate(qs), np.concatenate(ps), np.concatenate(Ks)
    order = np.argsort(qi, kind="stable")
    gx, gy, source = np.concatenate(ghost_x), np.concatenate(ghost_y), np.concatenate(ghost_q)
    offset = np.full(gx.size, float(Tb)) if wall_value is None else np.asarray(
        wall_value(gx, gy), dtype=float) * np.ones(gx.size)
    ghosts = Ghosts(x=gx, y=gy, source=source, sign=np.zeros(gx.size), offset=offset)
    return qi[order], pj[order], K[order], ghosts
