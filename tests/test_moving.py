"""Lagrangian SPH in plane Couette flow (sphstudy.motion: flows, neighbour_lists, heat): the
periodic cell list against scipy's periodic kd-tree, the displacement list's rebuilds against a
list rebuilt at every stage (and a control that a too lax threshold is caught), the numba kernels
against the numpy ones, Brookshaw's conservation and direction, the consistent Laplacian's
exactness on quadratics at sheared positions, the lattice's return at integer strain, and unknown
names refused."""
import numpy as np
import pytest
from scipy.spatial import cKDTree

from sphstudy.motion.heat import FlowHeat, MovingHeat, RHS, ShearedRowsHeat, SingularMoments
from sphstudy.motion.neighbour_lists import DisplacementList, periodic_pairs
from sphstudy.sph.compiled_kernels import kernel_arrays
from sphstudy.sph.kernels import KERNELS, KERNEL_FLAGS, SUPPORT_FACTORS
from sphstudy.scenes.couette import channel_particles

H, N_ROWS, GAMMA, H_OVER_DX, ALPHA = 5.0, 21, 0.8, 1.25, 1.3
DX = H / (N_ROWS - 1)
H_SPH = H_OVER_DX * DX
SUPPORT = 2.0 * H_SPH  # cubic spline


def scene(Lx=5.0, n=N_ROWS, support=SUPPORT):
    return channel_particles(H, Lx, n, GAMMA, support)


def reference_pairs(x, y, Lx, radius):
    """Unordered pairs closer than radius by scipy's periodic kd-tree (y shifted and boxed so that
    it never wraps within radius)."""
    y_shift = y - y.min()
    box = [Lx, y_shift.max() + 3.0 * radius]
    tree = cKDTree(np.c_[x, y_shift], boxsize=box)
    return {tuple(p) for p in tree.query_pairs(radius, output_type="ndarray")}


def as_set(pi, pj):
    assert np.all(pi < pj)
    pairs = set(zip(pi.tolist(), pj.tolist()))
    assert len(pairs) == pi.size  # each unordered pair once
    return pairs


def rhs(x, y, T, pairs, sc, laplacian="brookshaw", evolving=None, kernel="cubic_spline", h=H_SPH):
    evolving = sc.evolving if evolving is None else evolving
    out = np.full(evolving.size, np.nan)
    result = RHS[laplacian](x, y, T, *pairs, KERNEL_FLAGS[kernel], h, sc.volume, ALPHA,
                         sc.motion.Lx, evolving, out)
    return out, result


@pytest.mark.parametrize("name", sorted(KERNEL_FLAGS))
def test_numba_kernels_equal_the_numpy_ones(name):
    kernel, h = KERNELS[name], 0.37
    r = np.concatenate([np.linspace(0.0, 1.2 * kernel.support(h), 997), h * np.arange(4.0)])
    w, dw = kernel_arrays(KERNEL_FLAGS[name], r, h)
    np.testing.assert_allclose(w, kernel.value(r, h), rtol=1e-12, atol=1e-14 * kernel.value(0.0, h))
    scale = np.abs(kernel.dwdr(r, h)).max()
    np.testing.assert_allclose(dw, kernel.dwdr(r, h), rtol=1e-12, atol=1e-14 * scale)
    assert SUPPORT_FACTORS[KERNEL_FLAGS[name]] == kernel.support_factor
    assert np.all(w[r >= kernel.support(h)] == 0.0) and np.all(dw[r >= kernel.support(h)] == 0.0)


@pytest.mark.parametrize("strain", [0.0, 0.37, 1.0, 2.71, 13.3])
def test_periodic_cell_list_equals_the_periodic_kd_tree(strain):
    sc = scene()
    x, y = sc.motion.positions(strain / GAMMA)
    assert np.all((0.0 <= x) & (x < sc.motion.Lx))
    radius = 1.4 * SUPPORT
    assert as_set(*periodic_pairs(x, y, sc.motion.Lx, radius)) == reference_pairs(x, y, sc.motion.Lx, radius)


def test_periodic_cell_list_on_scattered_points_and_its_filters():
    rng = np.random.default_rng(7)
    Lx, radius = 4.3, 0.61
    x, y = rng.uniform(0.0, Lx, 900), rng.uniform(-1.0, 3.0, 900)
    reference = reference_pairs(x, y, Lx, radius)
    assert as_set(*periodic_pairs(x, y, Lx, radius)) == reference
    needed = rng.random(900) < 0.3
    filtered = {(i, j) for i, j in reference if needed[i] or needed[j]}
    assert as_set(*periodic_pairs(x, y, Lx, radius, needed)) == filtered
    with pytest.raises(ValueError):
        periodic_pairs(x, y, Lx, Lx / 2.5)


def inside_support(pairs, x, y, Lx, support):
    """The pairs of a list closer than the support, as an (n, 2) array of (smaller, larger) index,
    sorted: the displacement list's pairs come in no particular order."""
    pi, pj = pairs
    d = x[pi] - x[pj]
    d -= Lx * np.round(d / Lx)
    keep = d * d + (y[pi] - y[pj]) ** 2 < support**2
    both = np.c_[np.minimum(pi, pj)[keep], np.maximum(pi, pj)[keep]]
    return both[np.lexsort((both[:, 1], both[:, 0]))]


def stage_times(strain_end=3.0, steps=60):
    """The stage times of RK4 with dt = strain_end / steps / gamma: t, t + dt/2 (twice), t + dt."""
    dt = strain_end / steps / GAMMA
    return [t + c * dt for t in dt * np.arange(steps) for c in (0.0, 0.5, 0.5, 1.0)]


def listed_against_fresh(neighbours, sc, T):
    """Largest |RHS(displacement list) - RHS(list rebuilt at every stage)| / max |RHS| over the
    stages of a sheared run, and whether the pairs inside the support always agreed."""
    worst, same = 0.0, True
    for t in stage_times():
        x, y = sc.motion.positions(t)
        fresh = periodic_pairs(x, y, sc.motion.Lx, SUPPORT, neighbours.needed)
        listed = neighbours.pairs(x, y)
        mine, everything = (inside_support(p, x, y, sc.motion.Lx, SUPPORT) for p in (listed, fresh))
        same &= np.array_equal(mine, everything)
        a, _ = rhs(x, y, T, listed, sc)
        b, _ = rhs(x, y, T, fresh, sc)
        worst = max(worst, np.abs(a - b).max() / np.abs(b).max())
    return worst, same


def test_the_displacement_list_misses_no_pair_of_the_sheared_channel_and_a_lax_threshold_is_caught():
    """The general path's list (``MovingHeat``'s) follows the channel's shear by displacements
    alone: the pairs within the support and the right-hand side at every RK4 stage to strain 3 are
    those of a list rebuilt at that stage, with fewer rebuilds than stages (the rule bounds the
    fastest particle's displacement, not the neighbours' relative one: more rebuilds than shear
    alone would need); a list never rebuilt misses pairs, and the comparison sees it."""
    sc = scene()
    T = np.random.default_rng(3).uniform(0.0, 1.0, sc.motion.x0.size)
    needed = np.zeros(T.size, bool)
    needed[sc.evolving] = True
    listed = DisplacementList(SUPPORT, None, sc.motion.Lx, np.inf, needed)
    worst, same = listed_against_fresh(listed, sc, T)
    assert same and worst <= 1e-13
    assert 3 <= listed.rebuilds < len(stage_times()) / 4  # it moved, and the skin served many stages
    careless = DisplacementList(SUPPORT, None, sc.motion.Lx, np.inf, needed, threshold=np.inf)
    worst, same = listed_against_fresh(careless, sc, T)
    assert not same and worst > 1e-6


def test_brookshaw_conserves_heat_and_sends_it_from_hot_to_cold():
    sc = scene()
    x, y = sc.motion.positions(0.37 / GAMMA)
    pairs = periodic_pairs(x, y, sc.motion.Lx, SUPPORT * 1.3)  # extra pairs beyond the support
    everyone = np.arange(x.size)
    T = np.random.default_rng(5).normal(size=x.size)
    f, _ = rhs(x, y, T, pairs, sc, evolving=everyone)
    # sum_i V f_i = V sum over pairs K_ij [(T_i - T_j) + (T_j - T_i)] = 0: nothing is held.
    assert abs(f.sum()) <= 1e-13 * np.abs(f).sum()
    hot = sc.evolving[sc.evolving.size // 2]
    T = np.zeros(x.size)
    T[hot] = 1.0
    f, _ = rhs(x, y, T, pairs, sc, evolving=everyone)
    d = x - x[hot]
    d -= sc.motion.Lx * np.round(d / sc.motion.Lx)
    r = np.hypot(d, y - y[hot])
    near = (r > 0) & (r < SUPPORT)
    assert f[hot] < 0 and np.all(f[near] > 0) and np.all(f[~near & (r > 0)] == 0.0)
    assert f[hot] == pytest.approx(-f[near].sum(), rel=1e-13)
    # Each pair's weight: 2 alpha V W'(r) / r, from the numpy kernel.
    K = 2 * ALPHA * sc.volume * KERNELS["cubic_spline"].dwdr(r[near], H_SPH) / r[near]
    np.testing.assert_allclose(f[near], -K, rtol=1e-12)


QUADRATIC = (0.7, -0.3, 0.45, 0.12, -0.21, 0.33)  # a + b x + c y + d x^2 + e x y + f y^2


@pytest.mark.parametrize("kernel", ["cubic_spline", "quintic_spline"])
@pytest.mark.parametrize("strain", [0.0, 0.3, 0.5, 1.7])
def test_consistent_rhs_is_exact_on_quadratics_at_sheared_positions(strain, kernel):
    support = KERNELS[kernel].support(H_SPH)
    sc = scene(Lx=15.0, support=support)
    x, y = sc.motion.positions(strain / GAMMA)
    a, b, c, d, e, f = QUADRATIC
    T = a + b * x + c * y + d * x * x + e * x * y + f * y * y
    pairs = periodic_pairs(x, y, sc.motion.Lx, 1.2 * support)
    out, bad = rhs(x, y, T, pairs, sc, "consistent", kernel=kernel)
    assert bad == 0
    xe = x[sc.evolving]
    far = (xe > 2 * support) & (xe < sc.motion.Lx - 2 * support)  # away from the wrap
    exact = ALPHA * 2 * (d + f)
    assert far.sum() > sc.evolving.size // 2
    np.testing.assert_allclose(out[far], exact, rtol=1e-9)
    # Not exact on a quartic: the check can fail (odd terms cancel on symmetric neighbourhoods).
    out, _ = rhs(x, y, T + 0.01 * x**4, pairs, sc, "consistent", kernel=kernel)
    assert np.abs(out[far] - (exact + ALPHA * 0.12 * xe[far] ** 2)).max() > 1e-6


def test_consistent_rhs_flags_singular_moment_matrices():
    sc = scene()
    x, y = sc.motion.positions(0.0)
    h = 0.6 * DX  # each particle sees only its four lattice neighbours: five unknowns
    pairs = periodic_pairs(x, y, sc.motion.Lx, 2 * h)
    out, bad = rhs(x, y, np.ones(x.size), pairs, sc, "consistent", h=h)
    assert bad == sc.evolving.size and np.isnan(out).all()
    heat = MovingHeat(sc.motion, sc.evolving, np.zeros(x.size), "consistent", h=h, volume=sc.volume)
    with pytest.raises(SingularMoments):
        heat(0.0, np.ones(sc.evolving.size), np.empty(sc.evolving.size))


def field(x, y, Lx):
    return np.sin(2 * np.pi * x / Lx) * np.cos(y) + 0.1 * y * y


def test_the_lattice_repeats_at_integer_strain():
    sc = scene(Lx=5.0)  # n odd: each row moves a whole number of dx per unit strain
    x0, y0 = sc.motion.positions(0.0)
    x1, y1 = sc.motion.positions(1.0 / GAMMA)
    sites = lambda x, y: {(int(round(a / DX)) % sc.nx, int(round(b / DX))) for a, b in zip(x, y)}
    assert sites(x1, y1) == sites(x0, y0) and len(sites(x0, y0)) == x0.size
    assert np.abs((x1 / DX + 0.5) % 1.0 - 0.5).max() < 1e-9  # on the lattice, not just rounded to it
    at_half = sc.motion.positions(0.5 / GAMMA)[0]
    assert np.abs((at_half / DX + 0.5) % 1.0 - 0.5).max() > 0.4  # in between, rows are off it
    # The same field on the same set of positions: the same RHS at the same sites.
    Lx = sc.motion.Lx
    f0, _ = rhs(x0, y0, field(x0, y0, Lx), periodic_pairs(x0, y0, Lx, SUPPORT), sc)
    f1, _ = rhs(x1, y1, field(x1, y1, Lx), periodic_pairs(x1, y1, Lx, SUPPORT), sc)
    index0 = {(int(round(x0[p] / DX)) % sc.nx, sc.row[p]): k for k, p in enumerate(sc.evolving)}
    match = np.array([index0[int(round(x1[p] / DX)) % sc.nx, sc.row[p]] for p in sc.evolving])
    assert np.any(match != np.arange(match.size))  # the particles did move
    np.testing.assert_allclose(f1, f0[match], rtol=0, atol=1e-11 * np.abs(f0).max())


def test_moving_heat_uses_each_stage_time_and_the_held_temperatures():
    sc = scene()
    held = np.zeros(sc.motion.x0.size)
    held[sc.bottom], held[sc.top] = 1.0, -2.0
    heat = MovingHeat(sc.motion, sc.evolving, held, "brookshaw", h=H_OVER_DX * sc.dx, volume=sc.volume,
                      alpha=ALPHA)
    u = np.random.default_rng(1).uniform(size=sc.evolving.size)
    T = np.zeros(sc.motion.x0.size)
    T[sc.bottom], T[sc.top], T[sc.evolving] = 1.0, -2.0, u
    for t in (0.0, 0.3, 0.31, 2.9, 0.1):  # also backwards in time
        out = heat(t, u, np.empty(u.size))
        x, y = sc.motion.positions(t)
        expected, _ = rhs(x, y, T, periodic_pairs(x, y, sc.motion.Lx, SUPPORT), sc)
        np.testing.assert_allclose(out, expected, rtol=0, atol=1e-13 * np.abs(expected).max())
    assert not np.allclose(heat(0.0, u, np.empty(u.size)), heat(0.3, u, np.empty(u.size)))


@pytest.mark.parametrize("laplacian", ["brookshaw", "consistent"])
@pytest.mark.parametrize("kernel", ["cubic_spline", "quintic_spline"])
def test_the_row_stencil_is_the_neighbour_lists_right_hand_side(laplacian, kernel):
    """Rows that move rigidly see their neighbours at one set of offsets: the weights once per row
    (ShearedRowsHeat) give MovingHeat's right-hand side (a displacement list, weights per pair), at
    sheared, wrapped and integer strains, held rows at their value."""
    support = SUPPORT_FACTORS[KERNEL_FLAGS[kernel]] * H_SPH
    sc = scene(support=support)
    held = np.zeros(sc.motion.x0.size)
    held[sc.bottom], held[sc.top] = 1.0, -2.0
    arguments = dict(laplacian=laplacian, kernel=kernel, h=H_SPH, volume=sc.volume, alpha=ALPHA)
    general = MovingHeat(sc.motion, sc.evolving, held, **arguments)
    stencil = ShearedRowsHeat(sc.motion, sc.nx, sc.evolving, held, **arguments)
    u = np.random.default_rng(7).uniform(-1.0, 1.0, sc.evolving.size)
    for t in (0.0, 0.37 / GAMMA, 1.0 / GAMMA, 2.71 / GAMMA, 13.3 / GAMMA):
        expected = general(t, u, np.empty(u.size))
        np.testing.assert_allclose(stencil(t, u, np.empty(u.size)), expected, rtol=0,
                                   atol=1e-12 * np.abs(expected).max())


def test_the_row_stencil_needs_whole_rows():
    sc = scene(support=SUPPORT_FACTORS[0] * H_SPH)
    held = np.zeros(sc.motion.x0.size)
    with pytest.raises(ValueError, match="whole consecutive rows"):
        ShearedRowsHeat(sc.motion, sc.nx, sc.evolving[1:], held, h=H_SPH, volume=sc.volume)


@pytest.mark.parametrize("laplacian, kernel", [("brookshw", "cubic_spline"), ("Consistent", "cubic_spline"),
                                               ("brookshaw", "gaussian")])
def test_an_unknown_laplacian_or_kernel_is_refused_by_every_moving_right_hand_side(laplacian, kernel):
    # The row stencil ran any name but "consistent" as Brookshaw.
    sc = scene()
    held = np.zeros(sc.motion.x0.size)
    common = dict(laplacian=laplacian, kernel=kernel, h=H_SPH, volume=sc.volume)
    with pytest.raises(ValueError, match="unknown"):
        ShearedRowsHeat(sc.motion, sc.nx, sc.evolving, held, **common)
    with pytest.raises(ValueError, match="unknown"):
        MovingHeat(sc.motion, sc.evolving, held, **common)
    with pytest.raises(ValueError, match="unknown"):
        FlowHeat(laplacian, kernel, H_SPH, sc.volume, ALPHA, 5.0, 1.0, 16)
