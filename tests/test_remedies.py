"""Remedies for disordered particles (sphstudy.motion.remedies). Remeshing: M4''s lattice moments and
derivative, the plain scatter's exact conservation of heat and first moments, uniform fields kept
by the normalised and label schemes (and not by the plain one), the label scheme's identity on
the lattice and agreement with the plain scatter under rigid translation, its order measured from
three n on particles moved by a smooth area-preserving map (third) and under random jitter
(second), its heat conservation's order, its refusal of particles out of lattice numbering.
Shifting: uniform fields kept, no shift on the lattice, less disorder (spread of C, nearest-neighbour
spacing ratio) after shifts, the Taylor correction against the exact field, the heat change linear
in the shift and far below the particle sum's own quadrature error, the renormalised gradient exact
on linear fields and equal to a numpy sum, the limiter, and particles on lines moving along them.
Pairs by scipy's periodic kd-tree."""
import numpy as np
import pytest
from scipy.spatial import cKDTree

from sphstudy.motion import remedies as rm
from sphstudy.sph.kernels import KERNELS
from sphstudy.sph.kernels import KERNEL_FLAGS

L = 20.0
K = 2.0 * np.pi / L
CUBIC = KERNEL_FLAGS["cubic_spline"]


def lattice(n):
    """Nodes (i dx, j dx) at entry j n + i."""
    i, j = np.meshgrid(np.arange(n), np.arange(n))
    return (i * L / n).ravel().astype(float), (j * L / n).ravel().astype(float)


def sheared(n):
    """The lattice moved by two shears (area-preserving, periodic, smooth; principal stretches up
    to about 2.6): what a smooth incompressible flow does to the particles."""
    x, y = lattice(n)
    x = x + np.sin(K * y + 0.4) / K
    y = y + np.sin(K * x + 1.1) / K
    return x % L, y % L


def jittered(n, eps, seed=0):
    """The lattice with each particle moved by up to eps dx along x and y, at random."""
    x, y = lattice(n)
    rng = np.random.default_rng(seed)
    dx = L / n
    return (x + eps * dx * rng.uniform(-1, 1, x.size)) % L, (y + eps * dx * rng.uniform(-1, 1, y.size)) % L


def field(x, y):
    """A smooth periodic field."""
    return np.sin(2 * K * x + 0.3) * np.cos(3 * K * y) + np.cos(K * (x - 2 * y))


def pairs(x, y, radius):
    """Each unordered pair closer than radius (periodic in x and y), pi < pj, sorted by (pi, pj)."""
    p = cKDTree(np.c_[x, y], boxsize=(L, L)).query_pairs(radius, output_type="ndarray")
    p = p[np.lexsort((p[:, 1], p[:, 0]))]
    return p[:, 0].astype(np.int32), p[:, 1].astype(np.int32)


def orders(errors):
    e = np.asarray(errors)
    return np.log2(e[:-1] / e[1:])


# ------------------------------------------------------------------------------------------- M4'
def test_m4_moments_on_the_lattice():
    """Partition of unity, zero first and second moments (quadratics reproduced), a third moment
    that does not vanish (so exactly third order), interpolation, and the stencil's derivative."""
    s = np.linspace(0.0, 0.999, 37)
    w, dw = np.empty(4), np.empty(4)
    third = []
    for si in s:
        rm._m4_stencil(si, w, dw)
        offset = np.arange(4) - 1 - si  # node minus point, in spacings
        assert np.allclose(w, [rm.m4(o) for o in offset], atol=1e-15)
        assert abs(w.sum() - 1) < 1e-14
        assert abs(w @ offset) < 1e-14
        assert abs(w @ offset**2) < 1e-14
        third.append(w @ offset**3)
        if 0.0 < si:  # central differences, off s = 0 where a stencil of four starts anew
            step = 1e-6
            wp, wm = np.empty(4), np.empty(4)
            rm._m4_stencil(si + step, wp, np.empty(4))
            rm._m4_stencil(si - step, wm, np.empty(4))
            assert np.allclose(dw, (wp - wm) / (2 * step), atol=1e-7)
    assert max(np.abs(third)) > 0.05
    assert [rm.m4(v) for v in (0.0, 1.0, -1.0, 2.0, 2.5)] == [1.0, 0.0, 0.0, 0.0, 0.0]


def test_plain_scatter_is_exact_on_a_translated_lattice():
    """The 2-D tensor product keeps a quadratic exactly from any rigidly moved lattice."""
    n = 32
    x, y = lattice(n)
    xs, ys = (x + 0.37 * L / n) % L, (y - 0.81 * L / n) % L
    xn, yn = lattice(n)
    cx, cy = 10.3, 9.6  # a quadratic, away from the edges where the periodic wrap would cut it
    def quadratic(a, b):
        a, b = a - cx, b - cy
        return 1 + 0.3 * a - 0.2 * b + 0.05 * a * b + 0.02 * a * a
    inner = (np.abs(xn - cx) < 6) & (np.abs(yn - cy) < 6)
    out = rm.remesh(xs, ys, quadratic(xs, ys), L, n, "plain")
    assert np.abs(out - quadratic(xn, yn))[inner].max() < 1e-12


# ------------------------------------------------------------------------------------- remeshing
def test_plain_scatter_conserves_heat_and_first_moments_exactly():
    n = 32
    x, y = sheared(n)
    r2 = (x - 10.0)**2 + (y - 10.0)**2
    T = np.maximum(1 - r2 / 36.0, 0.0)**2  # zero beyond 6 cm from the centre: no periodic wrap
    xn, yn = lattice(n)
    out = rm.remesh(x, y, T, L, n, "plain")
    for weight_p, weight_n in ((1.0, 1.0), (x, xn), (y, yn)):
        assert np.sum(out * weight_n) == pytest.approx(np.sum(T * weight_p), rel=1e-13)


@pytest.mark.parametrize("scheme", ["normalised", "label"])
def test_uniform_fields_stay_uniform(scheme):
    x, y = sheared(32)
    out = rm.remesh(x, y, np.full(x.size, 3.5), L, 32, scheme)
    assert np.abs(out - 3.5).max() < 1e-13


def test_plain_scatter_does_not_keep_a_uniform_field_on_strained_particles():
    """The control: without normalisation a strain breaks the partition of unity, O(1)."""
    x, y = sheared(32)
    assert np.abs(rm.remesh(x, y, np.ones(x.size), L, 32, "plain") - 1).max() > 0.2


def test_label_remesh_is_the_identity_on_the_lattice_and_the_plain_scatter_under_translation():
    n = 32
    x, y = lattice(n)
    T = field(x, y)
    assert np.array_equal(rm.remesh(x, y, T, L, n), T)
    xs, ys = (x + 0.37 * L / n) % L, (y - 1.81 * L / n) % L
    assert np.abs(rm.remesh(xs, ys, T, L, n) - rm.remesh(xs, ys, T, L, n, "plain")).max() < 1e-12


def remesh_errors(particles, scheme, ns=(32, 64, 128)):
    """max |remeshed - exact| at the nodes, and |heat after - heat before|, per n."""
    errors, heat = [], []
    for n in ns:
        x, y = particles(n)
        xn, yn = lattice(n)
        out = rm.remesh(x, y, field(x, y), L, n, scheme)
        errors.append(np.abs(out - field(xn, yn)).max())
        heat.append(abs(out.sum() - field(x, y).sum()) * (L / n)**2)
    return errors, heat


def test_label_remesh_is_third_order_on_particles_moved_by_a_smooth_map():
    errors, heat = remesh_errors(sheared, "label")
    assert orders(errors).min() > 2.7
    assert orders(heat).min() > 2.5  # heat conserved to the third order or better
    normalised, _ = remesh_errors(sheared, "normalised")
    assert orders(normalised).max() < 1.2  # the normalised scatter is first order at best
    assert errors[-1] < normalised[-1] / 50


def test_label_remesh_is_second_order_under_random_jitter():
    errors, _ = remesh_errors(lambda n: jittered(n, 0.25, seed=n), "label")
    assert 1.6 < orders(errors).min() and orders(errors).max() < 2.4


def test_label_remesh_refuses_particles_out_of_lattice_numbering():
    n = 16
    x, y = sheared(n)
    order = np.random.default_rng(3).permutation(n * n)
    with pytest.raises(ValueError, match="could not be inverted"):
        rm.remesh(x[order], y[order], field(x, y)[order], L, n)
    with pytest.raises(ValueError, match="needs the n"):
        rm.remesh(x[:-1], y[:-1], field(x, y)[:-1], L, n)


# -------------------------------------------------------------------------------------- shifting
N_SHIFT = 48
DX = L / N_SHIFT
H = 1.25 * DX
V = DX * DX
REACH = 2.0 * H  # cubic spline


def concentration(x, y, pi, pj):
    """C_i = sum_j V W_ij (itself included), by numpy."""
    d = np.hypot(*[(a[pj] - a[pi] + L / 2) % L - L / 2 for a in (x, y)])
    w = V * KERNELS["cubic_spline"].value(d, H)
    c = np.full(x.size, V * KERNELS["cubic_spline"].value(0.0, H))
    np.add.at(c, pi, w)
    np.add.at(c, pj, w)
    return c


def spacings(x, y):
    """(largest / smallest, standard deviation / mean) of the nearest-neighbour distances."""
    d = cKDTree(np.c_[x, y], boxsize=(L, L)).query(np.c_[x, y], k=2)[0][:, 1]
    return d.max() / d.min(), d.std() / d.mean()


def moved(x, y, xn, yn):
    """|x_new - x| by the minimum image."""
    return np.hypot((xn - x + L / 2) % L - L / 2, (yn - y + L / 2) % L - L / 2)


def shift(x, y, T, **options):
    return rm.fickian_shift(x, y, T, *pairs(x, y, REACH), CUBIC, H, V, L, **options)


def test_uniform_field_is_unchanged_by_a_shift():
    x, y = jittered(N_SHIFT, 0.3)
    xn, yn, T = shift(x, y, np.full(x.size, 2.25))
    assert np.all(T == 2.25)
    assert moved(x, y, xn, yn).max() > 0.05 * DX  # and the particles did move
    assert xn.min() >= 0 and xn.max() < L and yn.min() >= 0 and yn.max() < L


def test_no_shift_on_the_lattice():
    x, y = lattice(N_SHIFT)
    xn, yn, T = shift(x, y, field(x, y))
    assert moved(x, y, xn, yn).max() < 1e-13 * DX
    assert np.abs(T - field(x, y)).max() < 1e-12


def test_shifts_reduce_the_disorder():
    x0, y0 = jittered(N_SHIFT, 0.3)
    spread0, (ratio0, variation0) = concentration(x0, y0, *pairs(x0, y0, REACH)).std(), spacings(x0, y0)
    x, y, T = x0, y0, field(x0, y0)
    for _ in range(5):
        x, y, T = shift(x, y, T)
    spread, (ratio, variation) = concentration(x, y, *pairs(x, y, REACH)).std(), spacings(x, y)
    assert spread < spread0 / 4  # measured 0.085 -> 0.015
    assert variation < 0.75 * variation0  # 0.18 -> 0.12
    # The closest pairs part slowly (W' -> 0 as r -> 0 for the cubic spline): 2.67 -> 2.45.
    assert ratio < 0.95 * ratio0
    # the carried field stays near the exact field at the new positions (uncorrected: T0)
    assert np.abs(T - field(x, y)).max() < np.abs(field(x0, y0) - field(x, y)).max() / 5


def test_taylor_correction_and_heat_change_scale_with_the_shift():
    """T_new against the exact field at the new positions: the Taylor term removes the O(dr)
    error, leaving O(dr h) (halves with the shift). The heat sum V T changes linearly in dr (not
    as dr^2: the particle sum is itself a quadrature whose error on disordered particles is O(1) in
    dr), and that change is far below the sum's own quadrature error there."""
    x, y = jittered(N_SHIFT, 0.3, seed=1)
    exact = 2 * 8 * np.pi  # integral of the Gaussian below; field() integrates to 0
    def spot(a, b):
        return field(a, b) + 2 * np.exp(-((a - 10)**2 + (b - 10)**2) / 8)
    T = spot(x, y)
    errors, uncorrected, heat = [], [], []
    for coefficient in (0.25, 0.125):
        xn, yn, Tn = shift(x, y, T, coefficient=coefficient)
        errors.append(np.abs(Tn - spot(xn, yn)).max())
        uncorrected.append(np.abs(T - spot(xn, yn)).max())
        heat.append(V * (Tn.sum() - T.sum()))
    assert errors[0] < uncorrected[0] / 5  # measured 0.008 against 0.064
    assert 1.8 < errors[0] / errors[1] < 3.0  # O(dr h), and O(dr^2) from the curvature
    assert 1.8 < heat[0] / heat[1] < 2.2  # linear in dr
    assert abs(heat[0]) < 0.05 * abs(V * T.sum() - exact)


def test_renormalised_gradient_is_exact_on_linear_fields_and_matches_numpy():
    x, y = jittered(N_SHIFT, 0.35, seed=2)
    pi, pj = pairs(x, y, REACH)
    inner = (np.minimum(x, L - x) > 2 * REACH) & (np.minimum(y, L - y) > 2 * REACH)
    g = rm.renormalised_gradient(x, y, 1.5 + 0.7 * x - 0.4 * y, pi, pj, CUBIC, H, V, L)
    assert np.abs(g[inner] - [0.7, -0.4]).max() < 1e-12
    # the same sums by numpy on a smooth periodic field
    T = field(x, y)
    d = np.c_[(x[pj] - x[pi] + L / 2) % L - L / 2, (y[pj] - y[pi] + L / 2) % L - L / 2]
    r = np.hypot(d[:, 0], d[:, 1])
    f = -V * KERNELS["cubic_spline"].dwdr(r, H) / r
    B = np.zeros((x.size, 2, 2))
    a = np.zeros((x.size, 2))
    for side in (pi, pj):
        np.add.at(B, side, f[:, None, None] * d[:, :, None] * d[:, None, :])
        np.add.at(a, side, (f * (T[pj] - T[pi]))[:, None] * d)
    reference = np.linalg.solve(B, a[:, :, None])[:, :, 0]
    g = rm.renormalised_gradient(x, y, T, pi, pj, CUBIC, H, V, L)
    assert np.abs(g - reference).max() < 1e-10
    assert np.abs(g - np.c_[2 * K * np.cos(2 * K * x + 0.3) * np.cos(3 * K * y)
                            - K * np.sin(K * (x - 2 * y)),
                            -3 * K * np.sin(2 * K * x + 0.3) * np.sin(3 * K * y)
                            + 2 * K * np.sin(K * (x - 2 * y))]).max() < 0.15  # first order: 0.11


def test_limit_caps_the_shift():
    x, y = jittered(N_SHIFT, 0.3)
    free = moved(x, y, *shift(x, y, field(x, y))[:2])
    capped = moved(x, y, *shift(x, y, field(x, y), limit=0.02)[:2])
    assert free.max() > 0.05 * DX
    assert capped.max() <= 0.02 * DX * (1 + 1e-12)
    assert np.mean(capped > 0.0199 * DX) > 0.1


def test_particles_on_lines_move_along_them_only():
    """Columns 3 h apart (no neighbour across): B is of rank one, the shift and the gradient
    along the column only, and the Taylor term still exact on a linear field."""
    columns, per_column = 8, 64
    spacing = L / per_column
    rng = np.random.default_rng(4)
    x = np.repeat(np.arange(columns) * L / columns, per_column) + 0.0
    y = (np.tile(np.arange(per_column) * spacing, columns)
         + 0.3 * spacing * rng.uniform(-1, 1, columns * per_column)) % L
    h = 1.25 * spacing
    assert L / columns > 2 * h
    def linear(a, b):
        return 0.4 * a + 0.9 * b
    T = linear(x, y)
    xn, yn, Tn = rm.fickian_shift(x, y, T, *pairs(x, y, 2 * h), CUBIC, h, spacing * spacing, L)
    assert np.array_equal(xn, x)
    assert moved(x, y, xn, yn).max() > 0.01 * spacing
    inner = np.minimum(y, L - y) > 3 * h  # T is linear, not periodic: not across y = 0
    assert np.abs(Tn - linear(xn, yn))[inner].max() < 1e-12
    with pytest.raises(ValueError, match="singular"):
        rm.renormalised_gradient(x, y, T, *pairs(x, y, 2 * h), CUBIC, h, spacing * spacing, L)
