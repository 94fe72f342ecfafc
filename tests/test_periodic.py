"""Moving particles in a box periodic in x and y, carried by the Taylor-Green cellular flow
(sphstudy.motion: flows, neighbour_lists, heat, disorder): the doubly periodic cell list against
scipy's periodic kd-tree, Brookshaw's conservation and the consistent Laplacian's exactness on
quadratics at positions the flow has disordered (and their invariance under a shift across the
wrap), the velocity against its stream function, the displacement-triggered list against one
rebuilt at every stage (and a control that a too loose trigger is caught), FlowHeat at rest against
the fixed Brookshaw operator, and the disorder measures on the lattice (the lattice factor's
error) and after the flow."""
import numpy as np
import pytest
from scipy.spatial import cKDTree

from sphstudy.motion.disorder import disorder
from sphstudy.motion.flows import taylor_green, wrap_into
from sphstudy.motion.heat import brookshaw_rhs, consistent_rhs, FlowHeat, moment_matrices, SingularMoments
from sphstudy.motion.neighbour_lists import DisplacementList, periodic_pairs
from sphstudy.sph.kernels import KERNEL_FLAGS
from sphstudy.stepping.runge_kutta import runge_kutta
from sphstudy.sph.kernels import KERNELS
from sphstudy.sph.laplacians import brookshaw_pairs
from sphstudy.study.lattice_factor import lattice_factor

N, L, H_OVER_DX, ALPHA, U0 = 32, 8.0, 1.25, 1.3, 1.0
DX = L / N
H = H_OVER_DX * DX
VOLUME = DX * DX
CUBIC = KERNEL_FLAGS["cubic_spline"]
SUPPORT = 2.0 * H


def lattice(n=N, box=L):
    """Nodes i dx, j dx (i, j = 0 .. n - 1) of the box, numbered row by row."""
    i, j = np.meshgrid(np.arange(n), np.arange(n))
    return i.ravel() * (box / n), j.ravel() * (box / n)


def advected(times, n=N, box=L, dt=0.05):
    """The lattice's positions carried by the flow (RK4) to each of ``times`` (s), unwrapped."""
    heat = FlowHeat("brookshaw", "cubic_spline", H_OVER_DX * box / n, (box / n) ** 2, ALPHA, box,
                    U0, n * n)
    steps = [int(round(t / dt)) for t in times]
    states = runge_kutta("rk4", heat, np.concatenate([np.zeros(n * n), *lattice(n, box)]), 0.0, dt,
                         steps).states
    return [heat.split(s)[1:] for s in states]


def wrapped(v, box=L):
    return wrap_into(np.ascontiguousarray(v, float), box, np.empty(len(v)))


def reference_pairs(x, y, Lx, Ly, radius):
    tree = cKDTree(np.c_[wrapped(x, Lx), wrapped(y, Ly)], boxsize=(Lx, Ly))
    return {tuple(p) for p in tree.query_pairs(radius, output_type="ndarray")}


def as_set(pi, pj, canonical=True):
    """The unordered pairs of a list, checking that each appears once (and pi < pj if canonical)."""
    if canonical:
        assert np.all(pi < pj)
        assert np.all(np.diff(pi.astype(np.int64) * (pj.max() + 1) + pj) > 0)  # sorted by (pi, pj)
    pairs = set(zip(np.minimum(pi, pj).tolist(), np.maximum(pi, pj).tolist()))
    assert len(pairs) == pi.size
    return pairs


@pytest.fixture(scope="module")
def disordered():
    """Positions after 0.5 s and 1 s of the flow (strain at the corners e^0.4, e^0.8; no moment
    matrix singular yet)."""
    return advected([0.5, 1.0])


def test_doubly_periodic_cell_list_equals_the_periodic_kd_tree(disordered):
    rng = np.random.default_rng(11)
    Lx, Ly, radius = 4.3, 3.1, 0.61
    x, y = rng.uniform(-Lx, 2 * Lx, 1500), rng.uniform(-0.5 * Ly, 1.5 * Ly, 1500)  # wrapped inside
    reference = reference_pairs(x, y, Lx, Ly, radius)
    assert as_set(*periodic_pairs(x, y, Lx, radius, Ly=Ly)) == reference
    needed = rng.random(x.size) < 0.3
    filtered = {(i, j) for i, j in reference if needed[i] or needed[j]}
    assert as_set(*periodic_pairs(x, y, Lx, radius, needed, Ly=Ly)) == filtered
    listed = DisplacementList(radius, 0.0, Lx, Ly).pairs(x, y)  # its own order: runs of pi
    assert as_set(*listed, canonical=False) == reference
    for x, y in disordered:
        for radius in (SUPPORT, 1.4 * SUPPORT, 0.2 * L):
            assert as_set(*periodic_pairs(x, y, L, radius, Ly=L)) == reference_pairs(x, y, L, L, radius)
    with pytest.raises(ValueError, match="Ly"):
        periodic_pairs(x, y, L, 0.3 * L, Ly=0.8 * L)


def test_brookshaw_conserves_heat_at_disordered_positions(disordered):
    x, y = (wrapped(v) for v in disordered[1])
    everyone = np.arange(x.size)
    pairs = periodic_pairs(x, y, L, 1.3 * SUPPORT, Ly=L)  # and pairs beyond the support
    T = np.random.default_rng(5).normal(size=x.size)
    out = brookshaw_rhs(x, y, T, *pairs, CUBIC, H, VOLUME, ALPHA, L, everyone, np.empty(x.size), L)
    # sum_i V dT_i/dt = V sum over pairs K_ij [(T_i - T_j) + (T_j - T_i)] = 0: the box is closed.
    assert abs(out.sum()) <= 1e-13 * np.abs(out).sum()
    hot = np.zeros(x.size)
    hot[0] = 1.0  # at the corner: its neighbours across both wraps warm up
    out = brookshaw_rhs(x, y, hot, *pairs, CUBIC, H, VOLUME, ALPHA, L, everyone, np.empty(x.size), L)
    d = np.hypot(*(v - v[0] - L * np.round((v - v[0]) / L) for v in (x, y)))
    near = (d > 0) & (d < SUPPORT)
    assert out[0] < 0 and np.all(out[near] > 0) and np.all(out[~near & (d > 0)] == 0.0)
    assert np.any(near & (x > L / 2) & (y > L / 2))  # some across both wraps


QUADRATIC = (0.7, -0.3, 0.45, 0.12, -0.21, 0.33)  # a + b x + c y + d x^2 + e x y + f y^2


def consistent(x, y, T, pairs):
    out = np.empty(x.size)
    bad = consistent_rhs(x, y, T, *pairs, CUBIC, H, VOLUME, ALPHA, L, np.arange(x.size), out, L)
    return out, bad


@pytest.mark.parametrize("which", [0, 1])
def test_consistent_rhs_is_exact_on_quadratics_at_disordered_positions(disordered, which):
    """Exact where the support does not cross the wrap (the quadratic is not periodic); shifted by
    half the box, those particles sit across both wraps and their right-hand side must not change."""
    x, y = (wrapped(v) for v in disordered[which])
    a, b, c, d, e, f = QUADRATIC
    T = a + b * x + c * y + d * x * x + e * x * y + f * y * y
    pairs = periodic_pairs(x, y, L, 1.2 * SUPPORT, Ly=L)
    out, bad = consistent(x, y, T, pairs)
    assert bad == 0
    inside = (np.minimum(x, L - x) > SUPPORT) & (np.minimum(y, L - y) > SUPPORT)
    assert inside.sum() > x.size // 3
    np.testing.assert_allclose(out[inside], ALPHA * 2 * (d + f), rtol=1e-9)
    xs, ys = wrapped(x + 0.5 * L), wrapped(y + 0.5 * L)
    shifted, bad = consistent(xs, ys, T, periodic_pairs(xs, ys, L, 1.2 * SUPPORT, Ly=L))
    assert bad == 0
    across = inside & (np.minimum(xs, L - xs) < SUPPORT) & (np.minimum(ys, L - ys) < SUPPORT)
    assert across.sum() > 10
    np.testing.assert_allclose(shifted[inside], out[inside], rtol=1e-9)
    # Not exact on a quartic: the check can fail.
    out, _ = consistent(x, y, T + 0.01 * x**4, pairs)
    assert np.abs(out[inside] - ALPHA * (2 * (d + f) + 0.12 * x[inside] ** 2)).max() > 1e-6


def psi(x, y):
    k = 2 * np.pi / L
    return U0 / k * np.sin(k * x) * np.sin(k * y)


def test_the_velocity_is_the_stream_functions_curl_and_divergence_free():
    rng = np.random.default_rng(2)
    x, y = rng.uniform(-L, 2 * L, 500), rng.uniform(-L, 2 * L, 500)
    e = 1e-4

    def velocity(x, y):
        return taylor_green(x, y, U0, L, np.empty(x.size), np.empty(x.size))

    u, v = velocity(x, y)
    # Central differences: errors O(e^2 k^3 U0 / k) ~ 1e-10, round-off ~ 1e-16 U0 / (k e) ~ 1e-11.
    np.testing.assert_allclose(u, (psi(x, y + e) - psi(x, y - e)) / (2 * e), rtol=0, atol=1e-8)
    np.testing.assert_allclose(v, -(psi(x + e, y) - psi(x - e, y)) / (2 * e), rtol=0, atol=1e-8)
    divergence = ((velocity(x + e, y)[0] - velocity(x - e, y)[0])
                  + (velocity(x, y + e)[1] - velocity(x, y - e)[1])) / (2 * e)
    assert np.abs(divergence).max() < 1e-8 * U0 * 2 * np.pi / L
    assert np.abs(u).max() > 0.9 * U0  # not trivially zero


def against_fresh_lists(heat, dt=0.05, steps=40):
    """Run RK4 on ``heat`` (a FlowHeat) and compare, at every stage, its right-hand side with the
    one from a list rebuilt at the stage's positions: (largest relative difference, calls)."""
    n = heat.n
    worst, calls = [0.0], [0]
    T0 = np.random.default_rng(4).uniform(0.0, 1.0, n)

    def f(t, state, out):
        heat(t, state, out)
        T, x, y = heat.split(state)
        x, y = wrapped(x, heat.Lx), wrapped(y, heat.Ly)
        fresh = periodic_pairs(x, y, heat.Lx, heat.reach, Ly=heat.Ly)
        expected = brookshaw_rhs(x, y, T, *fresh, heat.flag, heat.h, heat.volume, heat.alpha,
                                 heat.Lx, heat.everyone, np.empty(n), heat.Ly)
        worst[0] = max(worst[0], np.abs(out[:n] - expected).max() / np.abs(expected).max())
        calls[0] += 1
        return out

    runge_kutta("rk4", f, np.concatenate([T0, *lattice(16, 4.0)]), 0.0, dt, [steps])
    return worst[0], calls[0]


def test_the_displacement_list_misses_no_pair_and_a_loose_trigger_is_caught():
    """A 16 x 16 box of 4 cm: the support is a quarter of a cell, so neighbours move apart almost
    as fast as they move (k reach ~ 1), and 2 s (160 stages) turn the corners' strain to e^3."""
    def heat():
        return FlowHeat("brookshaw", "cubic_spline", H_OVER_DX * 0.25, 0.0625, ALPHA, 4.0, U0, 256)

    checked = heat()
    worst, calls = against_fresh_lists(checked)
    assert worst <= 1e-12
    assert checked.neighbours.threshold == 0.5 * checked.neighbours.skin
    assert 3 <= checked.neighbours.rebuilds < calls / 4  # reused across steps, yet rebuilt
    careless = heat()  # Control: the trigger at 2 skin (the list trusted four times too long).
    n = careless.neighbours
    careless.neighbours = DisplacementList(n.reach, n.skin, n.Lx, n.Ly, threshold=2 * n.skin)
    worst, _ = against_fresh_lists(careless)
    assert worst > 1e-6


def test_flow_heat_at_rest_is_the_fixed_brookshaw_operator():
    x, y = lattice()
    T = np.random.default_rng(8).normal(size=x.size)
    heat = FlowHeat("brookshaw", "cubic_spline", H, VOLUME, ALPHA, L, 0.0, x.size)
    state = np.concatenate([T, x, y])
    kept = state.copy()
    out = heat(0.0, state, np.full(state.size, np.nan))
    assert np.array_equal(state, kept)  # f must not change its argument
    dT, u, v = heat.split(out)
    assert np.all(u == 0.0) and np.all(v == 0.0)
    # The fixed scenes' Brookshaw weights (laplacians.py, numpy kernels) on scipy's periodic pairs.
    pairs = np.array(sorted(reference_pairs(x, y, L, L, SUPPORT)))
    q, p = np.r_[pairs[:, 0], pairs[:, 1]], np.r_[pairs[:, 1], pairs[:, 0]]
    rx, ry = ((v[q] - v[p]) - L * np.round((v[q] - v[p]) / L) for v in (x, y))
    K = brookshaw_pairs(q, rx, ry, np.hypot(rx, ry), KERNELS["cubic_spline"], H, VOLUME, ALPHA)
    expected = np.bincount(q, K * (T[q] - T[p]), x.size)
    np.testing.assert_allclose(dT, expected, rtol=0, atol=1e-12 * np.abs(expected).max())
    # Positions carried past the box (by whole periods) are wrapped back: the same right-hand side.
    elsewhere = heat(0.0, np.concatenate([T, x + 2 * L, y - L]), np.empty(state.size))
    np.testing.assert_allclose(heat.split(elsewhere)[0], dT, rtol=0, atol=1e-12 * np.abs(dT).max())


def test_flow_heat_raises_on_a_singular_moment_matrix():
    x, y = lattice()
    h = 0.6 * DX  # each particle sees only its four lattice neighbours: five unknowns
    heat = FlowHeat("consistent", "cubic_spline", h, VOLUME, ALPHA, L, U0, x.size)
    with pytest.raises(SingularMoments):
        heat(0.0, np.concatenate([np.ones(x.size), x, y]), np.empty(3 * x.size))


def test_moment_matrices_are_the_sums_they_claim(disordered):
    x, y = (wrapped(v) for v in disordered[1])
    some = np.array([0, 5, 77, 500, x.size - 1])
    pairs = periodic_pairs(x, y, L, 1.1 * SUPPORT, Ly=L)
    upper = moment_matrices(x, y, *pairs, CUBIC, H, VOLUME, L, some, L)
    rows, columns = np.triu_indices(5)
    for k, i in enumerate(some):  # brute force over every particle, minimum image
        a, b = ((v - v[i] - L * np.round((v - v[i]) / L)) / H for v in (x, y))
        w = VOLUME * KERNELS["cubic_spline"].value(H * np.hypot(a, b), H)
        w[i] = 0.0
        P = np.array([a, b, a * a / 2, a * b, b * b / 2])
        M = (w * P) @ P.T
        np.testing.assert_allclose(upper[k], M[rows, columns], rtol=1e-12, atol=1e-14)


def test_disorder_measures_on_the_lattice_and_after_the_flow(disordered):
    x, y = lattice()
    on_lattice = disorder(x, y, L, "cubic_spline", H, VOLUME)
    assert on_lattice.spacing_ratio == pytest.approx(1.0, abs=1e-12)
    # Brookshaw's Laplacian of |r - r_i|^2 on the full lattice is 4 S(h/dx): the lattice factor.
    assert on_lattice.brookshaw_error == pytest.approx(abs(lattice_factor(H_OVER_DX) - 1.0), rel=1e-9)
    assert 1.0 <= on_lattice.condition < 10.0
    # The lattice's scaled moment matrix, once by numpy from its definition.
    a, b = np.meshgrid(np.arange(-3, 4), np.arange(-3, 4))
    a, b = a.ravel() / H_OVER_DX, b.ravel() / H_OVER_DX
    w = KERNELS["cubic_spline"].value(np.hypot(a, b), 1.0)
    w[a.size // 2] = 0.0
    P = np.array([a, b, a * a / 2, a * b, b * b / 2])
    M = (w * P) @ P.T
    s = 1.0 / np.sqrt(np.diag(M))
    assert on_lattice.condition == pytest.approx(np.linalg.cond(s[:, None] * M * s[None, :]), rel=1e-9)
    previous = on_lattice
    for x, y in disordered:
        measures = disorder(x, y, L, "cubic_spline", H, VOLUME)
        assert measures.spacing_ratio > 1.2 * previous.spacing_ratio
        assert measures.condition > previous.condition
        assert measures.brookshaw_error > 3 * previous.brookshaw_error
        previous = measures
