"""The disk: its particles and their grid sites, the images through the circle, and the
Shortley-Weller reference, checked against geometry, exactness on quadratics and convergence."""
from dataclasses import replace

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from sphstudy.scenes.disk import GAP, circle_ghosts, disk_grid, disk_particles, shortley_weller_pairs
from sphstudy.sph.kernels import KERNELS
from sphstudy.methods.operators import assemble, assemble_full, fold, restrict, sph_pairs
from sphstudy.sph.particles import no_ghosts

R = 5.0
ALPHA = 2.5
KERNEL = KERNELS["cubic_spline"]
# Each monomial and its Laplacian; then a full quadratic a + b x + c y + d x^2 + e x y + f y^2.
QUADRATICS = [(lambda x, y: 1 + 0 * x, 0.0), (lambda x, y: x, 0.0), (lambda x, y: y, 0.0),
              (lambda x, y: x * x, 2.0), (lambda x, y: x * y, 0.0), (lambda x, y: y * y, 2.0),
              (lambda x, y: 3 - 2 * x + 0.5 * y + 0.7 * x * x - 1.1 * x * y - 0.3 * y * y, 2 * (0.7 - 0.3))]


def radius(x, y):
    return np.hypot(x - R, y - R)


# --- disk_particles -------------------------------------------------------------------------

@pytest.mark.parametrize("n", [21, 40, 81])
def test_particle_counts(n):
    """Interior sites fill the disk of radius R - dx/2 (Gauss's circle count, well within a quarter
    of the perimeter's cells); M = round(2 pi R / dx) wall particles on the circle at equal spacing
    ~dx; all volumes dx^2."""
    lat = disk_particles(R, n)
    dx = 2 * R / (n - 1)
    assert lat.dx == pytest.approx(dx, rel=1e-15) and lat.volume == pytest.approx(dx * dx)
    assert (lat.nx, lat.ny, lat.L, lat.H) == (n, n, 2 * R, 2 * R)
    perimeter_cells = 2 * np.pi * R / dx
    interior = lat.interior.size
    assert abs(interior - np.pi * (R - GAP * dx) ** 2 / dx**2) < 0.25 * perimeter_cells
    assert abs(interior - np.pi * R**2 / dx**2) < perimeter_cells
    wall = np.flatnonzero(lat.held)
    assert wall.size == round(perimeter_cells)
    np.testing.assert_allclose(radius(lat.x[wall], lat.y[wall]), R, rtol=1e-14)
    spacing = np.hypot(np.diff(lat.x[wall], append=lat.x[wall][0]),
                       np.diff(lat.y[wall], append=lat.y[wall][0]))
    np.testing.assert_allclose(spacing, spacing[0], rtol=1e-9)
    assert spacing[0] == pytest.approx(dx, rel=0.02)


@pytest.mark.parametrize("n", [21, 40])
def test_interior_is_every_site_beyond_the_gap(n):
    """Exactly the grid sites farther than GAP dx inside the circle (by floating distance here, by
    integers in the module), so none within dx/2 of any wall particle."""
    lat = disk_particles(R, n)
    dx = lat.dx
    i, j = np.meshgrid(np.arange(n), np.arange(n))
    expected = np.flatnonzero((R - radius(i * dx, j * dx) > GAP * dx).ravel())
    np.testing.assert_array_equal(lat.site[lat.interior], expected)
    inner, wall = lat.interior, np.flatnonzero(lat.held)
    assert (R - radius(lat.x[inner], lat.y[inner])).min() > GAP * dx
    closest = np.hypot(lat.x[inner][:, None] - lat.x[wall], lat.y[inner][:, None] - lat.y[wall]).min()
    assert closest > GAP * dx


def test_sites_are_unique_and_match_positions():
    lat = disk_particles(R, 21)
    inner, wall = lat.interior, np.flatnonzero(lat.held)
    assert np.unique(lat.site[inner]).size == inner.size and (lat.site[wall] == -1).all()
    j, i = np.divmod(lat.site[inner], lat.nx)
    np.testing.assert_array_equal(lat.x[inner], i * lat.dx)
    np.testing.assert_array_equal(lat.y[inner], j * lat.dx)


def test_jitter_moves_interior_particles_only():
    """The walls stay put; each interior particle moves by the draw of particles.lattice's generator
    (at most jitter dx per axis) and stays more than (GAP - sqrt(2) jitter) dx inside."""
    jitter, seed = 0.3, 7
    still, moved = disk_particles(R, 21), disk_particles(R, 21, jitter, seed)
    wall, inner = still.held, still.interior
    np.testing.assert_array_equal(moved.held, wall)
    np.testing.assert_array_equal(moved.site, still.site)
    np.testing.assert_array_equal(moved.x[wall], still.x[wall])
    np.testing.assert_array_equal(moved.y[wall], still.y[wall])
    shift = np.stack([moved.x[inner] - still.x[inner], moved.y[inner] - still.y[inner]]) / still.dx
    draw = np.random.default_rng(seed).uniform(-jitter, jitter, size=(2, inner.size))
    np.testing.assert_allclose(shift, draw, atol=1e-12)
    assert np.abs(shift).max() <= jitter and np.abs(shift).max() > 0.9 * jitter
    depth = R - radius(moved.x[inner], moved.y[inner])
    assert depth.min() > (GAP - np.sqrt(2) * jitter) * still.dx


def test_jitter_that_could_reach_the_circle_is_refused():
    with pytest.raises(ValueError, match="jitter"):
        disk_particles(R, 21, jitter=0.36)


# --- circle_ghosts ---------------------------------------------------------------------------

@pytest.mark.parametrize("jitter", [0.0, 0.2])
def test_images_through_the_circle(jitter):
    """Each image sits on its particle's ray at radius 2R - r (the midpoint on the circle); exactly
    the evolving particles closer than reach to the circle are imaged, with T_g = 2 Tb - T."""
    lat = disk_particles(R, 21, jitter, 3)
    reach, Tb = 2 * 1.28 * lat.dx, 4.0
    g = circle_ghosts(lat, R, reach, Tb)
    r = radius(lat.x, lat.y)
    expected = np.flatnonzero(~lat.held & (R - r < reach))
    np.testing.assert_array_equal(np.sort(g.source), expected)
    assert 0 < g.count < lat.interior.size
    sx, sy = lat.x[g.source] - R, lat.y[g.source] - R
    gx, gy = g.x - R, g.y - R
    np.testing.assert_allclose(np.hypot(gx, gy), 2 * R - r[g.source], rtol=1e-13)
    np.testing.assert_allclose(sx * gy - sy * gx, 0, atol=1e-12 * R * R)  # same line ...
    assert (sx * gx + sy * gy > 0).all()  # ... and the same side: the same ray
    np.testing.assert_allclose(radius((lat.x[g.source] + g.x) / 2, (lat.y[g.source] + g.y) / 2), R,
                               rtol=1e-13)
    assert (g.sign == -1).all() and (g.offset == 2 * Tb).all()
    T = np.random.default_rng(0).uniform(0, 10, lat.x.size)
    np.testing.assert_allclose((g.offset + g.sign * T[g.source] + T[g.source]) / 2, Tb)


def test_reach_beyond_the_radius_is_refused():
    lat = disk_particles(R, 11)
    with pytest.raises(ValueError, match="reach"):
        circle_ghosts(lat, R, 1.01 * R, 0.0)


# --- the finite-difference grid and Shortley-Weller ------------------------------------------

@pytest.mark.parametrize("n", [21, 40])
def test_fd_grid_is_every_site_strictly_inside(n):
    """disk_grid keeps every site with r < R (floating check, 1e-9 dx), drops those on the circle
    (n = 21 has the axis points and the 6-8-10 triples), has no wall particles, and contains SPH's
    interior sites plus the band within GAP dx of the circle."""
    grid, sph = disk_grid(R, n), disk_particles(R, n)
    dx = grid.dx
    i, j = np.meshgrid(np.arange(n), np.arange(n))
    depth = (R - radius(i * dx, j * dx)).ravel()
    np.testing.assert_array_equal(grid.site, np.flatnonzero(depth > 1e-9 * dx))
    if n == 21:
        assert (np.abs(depth) <= 1e-9 * dx).sum() == 4 + 8
    assert not grid.held.any() and grid.interior.size == grid.site.size
    j, i = np.divmod(grid.site, n)
    np.testing.assert_array_equal(grid.x, i * dx)
    band = np.setdiff1d(grid.site, sph.site[sph.interior])
    assert np.isin(sph.site[sph.interior], grid.site).all()
    assert (depth[band] <= GAP * dx).all() and (depth[band] > 0).all()


def sw_operator(n, Tb=0.0, wall_value=None, alpha=ALPHA):
    lat = disk_grid(R, n)
    qi, pj, K, ghosts = shortley_weller_pairs(lat, alpha, Tb, wall_value)
    return lat, ghosts, restrict(lat, *fold(lat, ghosts, qi, pj, K), Tb)


@pytest.mark.parametrize("n", [21, 40])
@pytest.mark.parametrize("field, laplacian", QUADRATICS)
def test_shortley_weller_is_exact_on_quadratics(n, field, laplacian):
    """A T + b = alpha * Laplacian at every site, those next to the circle included, with the wall
    value of the field itself at each crossing."""
    lat, ghosts, op = sw_operator(n, wall_value=field)
    T = field(lat.x, lat.y)
    scale = abs(op.A).max() * max(np.abs(T).max(), np.abs(ghosts.offset).max())
    assert np.abs(op.A @ T + op.b - ALPHA * laplacian).max() <= 1e-12 * scale


def test_constant_wall_temperature_is_steady():
    Tb = 3.0
    lat, ghosts, op = sw_operator(21, Tb=Tb)
    assert (ghosts.sign == 0).all() and (ghosts.offset == Tb).all()
    assert np.abs(op.A @ np.full(lat.x.size, Tb) + op.b).max() <= 1e-12 * abs(op.A).max() * Tb


def test_whole_arms_are_the_five_point_weights():
    """At a site whose four neighbours are inside, the pairs are those four at -alpha / dx^2; the
    cut arms make the operator non-symmetric; every crossing lies on the circle within dx of its
    site along an axis."""
    lat = disk_grid(R, 21)
    qi, pj, K, ghosts = shortley_weller_pairs(lat, ALPHA, 0.0)
    real = pj < lat.x.size
    whole = np.bincount(qi[real], minlength=lat.x.size) == 4
    rows = np.isin(qi, np.flatnonzero(whole))
    np.testing.assert_allclose(K[rows], -ALPHA / lat.dx**2, rtol=1e-14)
    offsets = np.hypot(lat.x[qi[rows]] - lat.x[pj[rows]], lat.y[qi[rows]] - lat.y[pj[rows]])
    np.testing.assert_allclose(offsets, lat.dx, rtol=1e-14)
    assert whole.sum() > 0.8 * whole.size and ghosts.count > 0
    np.testing.assert_allclose(radius(ghosts.x, ghosts.y), R, rtol=1e-13)
    arm_x, arm_y = ghosts.x - lat.x[ghosts.source], ghosts.y - lat.y[ghosts.source]
    assert ((arm_x == 0) ^ (arm_y == 0)).all()
    assert (np.hypot(arm_x, arm_y) <= lat.dx * (1 + 1e-12)).all()
    assert not sw_operator(21)[2].symmetric


def test_quadratic_poisson_solution_is_exact():
    """u = Tb + R^2 - r^2 (Laplacian -4, u = Tb on the circle) solves A u + b = -4 alpha to round-off."""
    Tb = 2.0
    lat, _, op = sw_operator(21, Tb=Tb)
    u = spla.spsolve(op.A.tocsc(), -4 * ALPHA - op.b)
    np.testing.assert_allclose(u, Tb + R**2 - radius(lat.x, lat.y) ** 2, rtol=0, atol=1e-10 * R**2)


def test_harmonic_solution_converges_at_second_order():
    """Laplace's equation with the wall values of u = cos(x/R) e^(y/R): the solution's largest error
    falls by ~4 per halving of dx (the cut rows' local error is only O(dx), the global O(dx^2))."""
    exact = lambda x, y: np.cos(x / R) * np.exp(y / R)  # noqa: E731
    errors = []
    for n in (21, 41, 81):
        lat, _, op = sw_operator(n, wall_value=exact)
        u = spla.spsolve(op.A.tocsc(), -op.b)
        errors.append(np.abs(u - exact(lat.x, lat.y)).max())
    orders = np.log2(np.array(errors[:-1]) / errors[1:])
    assert orders == pytest.approx(2.0, abs=0.15)


def test_shortley_weller_refuses_other_particle_sets():
    with pytest.raises(ValueError, match="wall particles"):
        shortley_weller_pairs(disk_particles(R, 21), ALPHA, 0.0)
    grid = disk_grid(R, 21)
    holed = replace(grid, **{k: np.delete(getattr(grid, k), 100) for k in ("x", "y", "held", "site")})
    with pytest.raises(ValueError, match="lacks"):
        shortley_weller_pairs(holed, ALPHA, 0.0)
    shifted = replace(grid, x=grid.x + 1e-3 * grid.dx)
    with pytest.raises(ValueError, match="jitter"):
        shortley_weller_pairs(shifted, ALPHA, 0.0)


# --- SPH on the disk -------------------------------------------------------------------------

@pytest.mark.parametrize("jitter", [0.0, 0.2])
def test_sph_with_circle_ghosts_keeps_a_constant_field(jitter):
    """Brookshaw with the wall particles at Tb and the images 2 Tb - T: T = Tb everywhere is steady."""
    Tb = 7.0
    lat = disk_particles(R, 21, jitter, 1)
    h = 1.28 * lat.dx
    ghosts = circle_ghosts(lat, R, KERNEL.support(h), Tb)
    op = assemble(lat, ghosts, KERNEL, "brookshaw", h, ALPHA, Tb)
    assert op.A.shape == (lat.interior.size,) * 2 and op.neighbours.min() > 0
    assert np.abs(op.A @ np.full(lat.interior.size, Tb) + op.b).max() <= 1e-12 * abs(op.A).max() * Tb


@pytest.mark.parametrize("jitter", [0.0, 0.2])
@pytest.mark.parametrize("field, laplacian", QUADRATICS)
def test_consistent_laplacian_is_exact_on_quadratics_without_ghosts(jitter, field, laplacian):
    """The folded rows over all real particles (wall particles as columns): M T + c is alpha times
    the Laplacian at every interior particle, the rows next to the circle included."""
    lat = disk_particles(R, 21, jitter, 1)
    M, c, _ = assemble_full(lat, no_ghosts(), KERNEL, "consistent", 1.28 * lat.dx, ALPHA)
    T = field(lat.x, lat.y)
    assert np.abs(M @ T + c - ALPHA * laplacian).max() <= 1e-9 * abs(M).max() * np.abs(T).max()


def test_consistent_laplacian_is_exact_with_circle_ghosts_as_points():
    """With the images as neighbours carrying the field's own values (tests/test_consistent.py's
    check): still exact, so the ghosts' positions give every particle a solvable neighbourhood."""
    lat = disk_particles(R, 21, 0.2, 1)
    h = 1.28 * lat.dx
    ghosts = circle_ghosts(lat, R, KERNEL.support(h), 0.0)
    qi, pj, K = sph_pairs(lat, ghosts, KERNEL, "consistent", h, ALPHA)
    px, py = np.concatenate([lat.x, ghosts.x]), np.concatenate([lat.y, ghosts.y])
    field, laplacian = QUADRATICS[-1]
    inner = lat.interior
    terms = K * (field(lat.x[inner], lat.y[inner])[qi] - field(px, py)[pj])
    f = np.bincount(qi, weights=terms, minlength=inner.size)
    assert np.abs(f - ALPHA * laplacian).max() <= 1e-9 * np.abs(K).max() * np.abs(field(px, py)).max()
