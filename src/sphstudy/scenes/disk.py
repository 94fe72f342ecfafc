"""The disk: a disk of radius R at Ti, its circle held at Tb; a curved wall, which the lattice meets
at arbitrary points.

It verifies the solver off the lattice's own geometry: wall particles on a circle, images through
it, and the Shortley-Weller grid reference; its exact solution is a Fourier-Bessel series.

(T - Tb) / (Ti - Tb) = sum_n 2 / (lambda_n J1(lambda_n)) J0(lambda_n r / R) exp(-lambda_n^2 alpha t / R^2),
lambda_n the zeros of J0. Term count: lambda_n > (n - 1/4) pi and |2 / (lambda_n J1(lambda_n))|
falls with n, so the first omitted term is below TAIL times the first once
exp(-(lambda_n^2 - lambda_1^2) a t) < TAIL.

The particles, the curved-wall ghosts and the Shortley-Weller finite-difference reference:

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

scipy's Bessel functions are imported by the functions that evaluate them: a study's planning
reads the scene without scipy.
"""
import numpy as np

from . import analytic
from ..sph.kernels import KERNELS
from ..common.parameters import CaseError, Number, declare
from ..sph.particles import Ghosts, Lattice
from .base import Scene
from .plate import Plate

# The first zero of J0: the slowest mode's wave number times R.
FIRST_ZERO = 2.404825557695773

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
    inside the circle (R - r > dx/2; why 1/2: the comment on GAP); held False, site j * n + i,
    row-major with x fastest. Wall particles, after them: M = round(2 pi R / dx) at angles
    2 pi k / M on the circle, held True (held at Tb), site -1 (off the grid).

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
        held=np.concatenate([np.zeros(sites.size, bool), np.ones(M, bool)]),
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
    imaged = np.flatnonzero(~lat.held & (R - r < reach))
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
    fills the band within dx/2 of the circle. Fields: nx = ny = n, dx, L = H = 2R, held all
    False (the wall enters through ``shortley_weller_pairs``' ghosts), volume dx^2.
    """
    i, j, a, b, m, dx = _grid(R, n)
    sites = np.flatnonzero(a * a + b * b < m * m)
    return Lattice(x=i[sites] * dx, y=j[sites] * dx, nx=n, ny=n, dx=dx, L=2.0 * R, H=2.0 * R,
                   held=np.zeros(sites.size, bool), site=sites)


def shortley_weller_pairs(lat, alpha, Tb, wall_value=None):
    """Shortley-Weller five-point pairs on ``disk_grid(R, n)`` (the circle is where its sites end):
    (qi, pj, K, ghosts) for ``operator.fold``.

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
    if lat.held.any() or (lat.site < 0).any():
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


def bessel_j0_zeros(count):
    """The first ``count`` zeros of J0, to round-off: McMahon's expansion, then Newton's method.

    Vectorised, so millions of zeros cost a fraction of a second (scipy's jn_zeros is slower there).
    """
    from scipy.special import j0, j1
    b = np.pi * (np.arange(1, int(count) + 1) - 0.25)
    z = b + 1.0 / (8 * b) - 124.0 / (3 * (8 * b) ** 3) + 120928.0 / (15 * (8 * b) ** 5)
    eps = np.finfo(float).eps
    for _ in range(20):
        step = j0(z) / j1(z)  # J0' = -J1
        z = z + step
        if np.all(np.abs(step) <= 4.0 * eps * z):
            return z
    raise RuntimeError("bessel_j0_zeros did not converge")  # pragma: no cover


def disk_terms_needed(radius, alpha, t):
    """Number of terms n = 1, 2, ... whose first omitted term is below round-off of the first."""
    m = 0.25 + np.sqrt(-np.log(analytic.TAIL) * radius**2 / (alpha * t) + FIRST_ZERO**2) / np.pi
    return analytic.counted_terms(int(np.floor(m)), t, f"R = {radius!r} cm, alpha = {alpha!r} cm2 s-1",
                                  disk_shortest_time(radius, alpha))


def disk_shortest_time(R, alpha):
    """The smallest t (s) at which ``disk_terms_needed`` sums the series within MAX_TERMS terms."""
    lam = np.pi * (analytic.MAX_TERMS - 1.25)
    return -np.log(analytic.TAIL) * R**2 / (alpha * (lam**2 - FIRST_ZERO**2))


def _mode(lam, s):
    """The Fourier-Bessel modes J0(lambda_n r / R) at s = r / R, shape (lam.size, *s.shape)."""
    from scipy.special import j0
    return j0(np.multiply.outer(lam, s))


def disk_temperature(x, y, t, cx, cy, R, alpha, Ti, Tb):
    """Exact T (degree_Celsius) of the disk of centre (cx, cy) and radius R (cm) at the points (x, y).

    Points with r <= R are summed (r = R gives Tb to round-off); points outside the disk get Tb.
    At t = 0 the initial value is returned: Ti for r < R, Tb for r >= R.
    """
    from scipy.special import j1
    r = np.hypot(np.asarray(x, dtype=float) - cx, np.asarray(y, dtype=float) - cy)
    analytic.check_time(t)
    if t == 0:
        return np.where(r < R, float(Ti), float(Tb))
    lam = bessel_j0_zeros(disk_terms_needed(R, alpha, t))
    s = np.minimum(r / R, 1.0).ravel()
    result = analytic.modal_sum(lam, lambda lc: 2.0 / (lc * j1(lc)) * np.exp(-lc**2 * alpha * t / R**2),
                                lambda lc: _mode(lc, s), s.shape).reshape(r.shape)
    return np.where(r > R, float(Tb), Tb + (Ti - Tb) * result)


class Disk(Scene):
    """A disk of radius R centred at (R, R), at Ti inside, its circle held at Tb. SPH: the lattice
    sites beyond GAP dx of the circle and wall particles on it (``disk_particles``), ghosts
    mirrored through the circle; the grid reference: five-point FD with the Shortley-Weller rule
    at the circle (``shortley_weller_pairs``)."""

    name = "disk"
    title = "The disk"
    parameters = {"R": declare(5.0, "cm", "disk radius", Number(1e-6, 1e6, closed_below=True, closed_above=True),
                               follows="times"),
                  "Tb": Plate.parameters["Tb"]}

    def extent(self, case):
        return 2.0 * case.R, 2.0 * case.R

    def particle_estimate(self, case):
        across = case.R / case.dx
        return int(np.pi * across**2 + 2.0 * np.pi * across) + 1

    def check(self, case):
        if case.jitter >= GAP / np.sqrt(2.0):
            raise CaseError(f"<<jitter>> = {case.jitter!r}: on the disk must be below "
                            f"{GAP / np.sqrt(2.0):.4f}, so that no shifted particle reaches the "
                            f"circle (the lattice sites nearest it are {GAP:g} dx away)")
        reach = KERNELS[case.kernel].support(case.h_range[1])
        if case.method == "sph" and case.ghost and reach > case.R:
            raise CaseError(f"<<h_over_dx>> = {case.h_over_dx!r}: the kernel's support {reach:.4g} cm "
                            f"exceeds the disk radius R = {case.R!r} cm, and the images through the "
                            "circle are a near-wall rule; use a smaller h/dx or a larger n")

    def particles(self, case):
        return disk_particles(case.R, case.n, case.jitter, case.seed)

    def ghosts(self, case, lat, reach):
        return circle_ghosts(lat, case.R, reach, case.Tb)

    def fd(self, case):
        lat = disk_grid(case.R, case.n)
        qi, pj, K, ghosts = shortley_weller_pairs(lat, case.alpha, case.Tb)
        return lat, ghosts, (qi, pj, K)

    def held_temperature(self, case):
        return case.Tb

    def exact(self, case, x, y, t):
        return disk_temperature(x, y, t, case.R, case.R, case.R, case.alpha, case.Ti, case.Tb)

    def slowest_rate(self, case):
        """The series' first term's decay rate (s^-1)."""
        return -case.alpha * (FIRST_ZERO / case.R) ** 2

    def envelope(self, case, x, y):
        """The series' first term: the continuum's slowest mode at the points."""
        return _mode(FIRST_ZERO, np.hypot(x - case.R, y - case.R) / case.R)

    def shortest_time(self, case):
        return disk_shortest_time(case.R, case.alpha)

    def wall_distance(self, case, x, y):
        return case.R - np.hypot(x - case.R, y - case.R)
