"""A smoothing length that varies in space: the field, the pair mean keeping Brookshaw symmetric,
the constant case unchanged, the consistent Laplacian still exact, validation and names."""
import math

import numpy as np
import pytest

from sphstudy import Case, CaseError
from sphstudy.cases import cost
from sphstudy.methods import stability
from sphstudy.cases.names import case_from_name
from sphstudy.sph.kernels import KERNELS
from sphstudy.methods.operators import assemble, sph_method, sph_pairs
from sphstudy.sph.particles import dirichlet, lattice, no_ghosts, wall_images
from sphstudy.scenes import SCENES
from sphstudy.methods.smoothing import blend, smoothing_lengths
from sphstudy.running.fixed_problem import build

KERNEL = KERNELS["cubic_spline"]
ALPHA = 2.5
QUADRATICS = [(lambda x, y: 1 + 0 * x, 0.0), (lambda x, y: x, 0.0), (lambda x, y: y, 0.0),
              (lambda x, y: x * x, 2.0), (lambda x, y: x * y, 0.0), (lambda x, y: y * y, 2.0)]


def along_centre_line(case, points=2001):
    """Distances 0 .. L/2 from the wall x = 0 on the line y = H/2, and h there (cm)."""
    x = np.linspace(0.0, 0.5 * case.L, points)
    return x, smoothing_lengths(case, x, np.full_like(x, 0.5 * case.H))


def test_plate_wall_distance_is_the_nearest_edge():
    case = Case(L=10.0, H=5.0, n=21)
    x, y = np.array([0.0, 10.0, 3.0, 9.0, 5.0, 1.0]), np.array([2.0, 2.0, 0.0, 4.5, 2.5, 1.5])
    np.testing.assert_array_equal(SCENES["plate"].wall_distance(case, x, y), [0.0, 0.0, 0.0, 0.5, 2.5, 1.0])


@pytest.mark.parametrize("ratio", [0.8, 1.5])
@pytest.mark.parametrize("width", [2.0, 4.0, 8.0])
def test_field_is_the_walls_value_there_and_the_interiors_beyond_the_blend(ratio, width):
    case = Case(h_wall_ratio=ratio, h_blend=width)
    x, h = along_centre_line(case)
    assert h[0] == pytest.approx(ratio * case.h, rel=1e-15)
    beyond = x >= width * case.dx
    assert beyond.any() and (h[beyond] == case.h).all()
    steps = np.diff(h)
    assert (np.sign(ratio - 1) * steps <= 0).all() and (steps[~beyond[1:]] != 0).all()  # monotone


@pytest.mark.parametrize("ratio", [0.8, 1.5])
def test_field_has_no_kink_where_the_blend_ends_nor_at_the_wall(ratio):
    """C1: the one-sided slopes at q = 1 (end of the blend) and at the wall vanish as the step does
    (a linear ramp would keep a slope (ratio - 1) h / (blend dx) there)."""
    case = Case(h_wall_ratio=ratio, h_blend=4.0)
    end, ramp = case.h_blend * case.dx, abs(ratio - 1) * case.h / (case.h_blend * case.dx)
    y = np.full(2, 0.5 * case.H)
    for eps in (1e-2, 1e-3, 1e-4):
        for a, b in ((end - eps, end), (end, end + eps), (0.0, eps)):
            h = smoothing_lengths(case, np.array([a, b]), y)
            assert abs(h[1] - h[0]) / eps <= 4 * ramp * eps / (case.h_blend * case.dx)


def test_smooth_step_values():
    """s(q) = (1 - q)^2 (1 + 2q): s(0) = 1, s(1/2) = 1/2, s(1) = 0, and 1 / 0 outside [0, 1]."""
    np.testing.assert_array_equal(blend([-1.0, 0.0, 0.25, 0.5, 1.0, 3.0]), [1.0, 1.0, 0.84375, 0.5, 0.0, 0.0])


def particles(case):
    lat = lattice(case.L, case.H, case.n, case.jitter, case.seed)
    h = smoothing_lengths(case, lat.x, lat.y)
    ghosts = wall_images(lat, KERNEL.support(h.max()), [dirichlet(case.Tb)] * 4) if case.ghost else no_ghosts()
    return lat, ghosts, h


@pytest.mark.parametrize("ghost", [False, True])
@pytest.mark.parametrize("ratio, width", [(0.8, 4.0), (1.5, 2.0), (2.0, 8.0)])
def test_brookshaw_with_varying_h_is_symmetric_negative_definite(ghost, ratio, width):
    """h_ij = (h_i + h_j) / 2 gives K_ij = K_ji; with ghosts too, as every image of a particle
    within the largest support of a wall exists (the images of i near j and of j near i pair up)."""
    _, _, op, _ = build(Case(n=21, h_wall_ratio=ratio, h_blend=width, ghost=ghost))
    A = op.A.toarray()
    assert op.symmetric and np.abs(A - A.T).max() <= 1e-13 * np.abs(A).max()
    assert np.linalg.eigvalsh(A).max() < 0


def cubic_spline_slope(r, h):
    """dW/dr of the cubic spline, written out: 15 / (7 pi h^3) (-2R + 3/2 R^2 | -1/2 (2 - R)^2 | 0)."""
    R = r / h
    shape = -2 * R + 1.5 * R**2 if R < 1 else (-0.5 * (2 - R) ** 2 if R < 2 else 0.0)
    return 15 / (7 * math.pi * h**3) * shape


def test_a_pair_weight_uses_the_mean_smoothing_length():
    """Off the walls' ghosts' reach, A_qp = -K_qp = -2 alpha V W'(r, (h_q + h_p) / 2) / r."""
    case = Case(n=21, h_wall_ratio=1.5, h_blend=4.0, ghost=False, alpha=ALPHA)
    lat, ghosts, h = particles(case)
    _, op, _ = sph_method(case)
    inner = list(lat.interior)
    checked = 0
    for q, p in ((1 * 21 + 3, 2 * 21 + 4), (3 * 21 + 2, 3 * 21 + 4), (2 * 21 + 3, 4 * 21 + 3)):
        r = math.hypot(lat.x[q] - lat.x[p], lat.y[q] - lat.y[p])
        expected = -2 * ALPHA * lat.volume * cubic_spline_slope(r, 0.5 * (h[q] + h[p])) / r
        assert h[q] != h[p] and expected != 0
        assert op.A[inner.index(q), inner.index(p)] == pytest.approx(expected, rel=1e-12)
        checked += 1
    assert checked == 3


@pytest.mark.parametrize("laplacian", ["brookshaw", "consistent"])
@pytest.mark.parametrize("ghost", [False, True])
def test_ratio_one_is_the_constant_operator_exactly(laplacian, ghost):
    case = Case(n=21, h_over_dx=1.3, ghost=ghost, laplacian=laplacian, jitter=0.2, seed=2)
    lat, op, ghosts = sph_method(case)
    constant_ghosts = wall_images(lat, KERNEL.support(case.h), [dirichlet(0.0)] * 4) if ghost else no_ghosts()
    constant = assemble(lat, constant_ghosts, KERNEL, laplacian, case.h, case.alpha, 0.0)
    assert ghosts.count == constant_ghosts.count
    assert (op.A != constant.A).nnz == 0 and op.A.nnz == constant.A.nnz
    np.testing.assert_array_equal(op.b, constant.b)
    np.testing.assert_array_equal(op.neighbours, constant.neighbours)


@pytest.mark.parametrize("ratio, width", [(0.7, 3.0), (1.6, 5.0)])
@pytest.mark.parametrize("ghost", [False, True])
@pytest.mark.parametrize("jitter", [0.0, 0.2])
def test_consistent_with_varying_h_is_exact_on_quadratics(ratio, width, ghost, jitter):
    """As tests/test_consistent.py: at every interior particle, ghosts as points, to round-off."""
    case = Case(n=21, h_wall_ratio=ratio, h_blend=width, ghost=ghost, jitter=jitter,
                seed=1 if jitter else 0, laplacian="consistent")
    lat, ghosts, h = particles(case)
    assert np.ptp(h[lat.interior]) > 0.5 * abs(ratio - 1) * case.h
    qi, pj, K = sph_pairs(lat, ghosts, KERNEL, "consistent", h, ALPHA)
    px, py = np.concatenate([lat.x, ghosts.x]), np.concatenate([lat.y, ghosts.y])
    inner = lat.interior
    for field, expected in QUADRATICS:
        T_p, T_q = field(px, py)[pj], field(lat.x[inner], lat.y[inner])[qi]
        f = np.bincount(qi, weights=K * (T_q - T_p), minlength=inner.size)
        scale = np.zeros(inner.size)
        np.maximum.at(scale, qi, np.abs(K) * np.maximum(np.abs(T_p), np.abs(T_q)))
        assert np.abs(f - ALPHA * expected).max() <= 1e-9 * scale.max()


def test_pairs_lie_within_their_mean_support():
    case = Case(n=21, h_wall_ratio=1.8, h_blend=3.0)
    lat, ghosts, h = particles(case)
    qi, pj, _ = sph_pairs(lat, ghosts, KERNEL, "brookshaw", h, 1.0)
    px, py = np.concatenate([lat.x, ghosts.x]), np.concatenate([lat.y, ghosts.y])
    hp = np.concatenate([h, h[ghosts.source]])
    q = lat.interior[qi]
    r = np.hypot(lat.x[q] - px[pj], lat.y[q] - py[pj])
    mean = 0.5 * (h[q] + hp[pj])
    assert (r < 2 * mean).all()
    # and every such pair is there: count them by brute force
    d = np.hypot(lat.x[lat.interior][:, None] - px[None, :], lat.y[lat.interior][:, None] - py[None, :])
    means = 0.5 * (h[lat.interior][:, None] + hp[None, :])
    assert qi.size == int(((d > 0) & (d < 2 * means)).sum())


def test_stability_estimate_takes_the_smallest_h_and_the_neighbour_estimate_the_largest():
    small, large = Case(n=21, h_wall_ratio=0.8), Case(n=21, h_wall_ratio=1.5)
    assert small.h_range == (pytest.approx(0.8 * small.h), small.h)
    assert cost.neighbours_estimate(large) == pytest.approx(math.pi * (2 * 1.5 * 1.28) ** 2)
    assert cost.neighbours_estimate(small) == pytest.approx(math.pi * (2 * 1.28) ** 2)
    lat, _, op, _ = build(small)
    limits = stability.analyse(op, lat, small)
    assert limits["dt_limit_monaghan_cleary"] == pytest.approx(0.15 * (0.8 * small.h) ** 2 / small.alpha)


@pytest.mark.parametrize("changes, parameter", [
    ({"h_wall_ratio": 0.0}, "h_wall_ratio"), ({"h_wall_ratio": -1.0}, "h_wall_ratio"),
    ({"h_wall_ratio": 4.5}, "h_wall_ratio"), ({"h_wall_ratio": "1.2"}, "h_wall_ratio"),
    ({"h_wall_ratio": True}, "h_wall_ratio"), ({"h_wall_ratio": float("nan")}, "h_wall_ratio"),
    ({"h_over_dx": 0.6, "h_wall_ratio": 0.8}, "h_wall_ratio"),
    ({"kernel": "quintic_spline", "h_over_dx": 0.5, "h_wall_ratio": 0.6}, "h_wall_ratio"),
    ({"h_wall_ratio": 0.8, "h_blend": 0.0}, "h_blend"), ({"h_wall_ratio": 0.8, "h_blend": -2.0}, "h_blend"),
    ({"h_wall_ratio": 0.8, "h_blend": math.inf}, "h_blend"),
    ({"h_blend": 2.0}, "h_blend"),  # the constant h has no blend
    ({"method": "fd", "ghost": False, "h_wall_ratio": 1.5}, "h_wall_ratio"),
])
def test_bad_smoothing_field_is_named(changes, parameter):
    with pytest.raises(CaseError, match=rf"^{parameter}\b"):
        Case(**changes)


def test_walls_h_at_the_kernels_minimum_is_refused_with_the_range():
    with pytest.raises(CaseError, match=r"h_wall_ratio = 0.8: .*0.48.*allowed range is \(0.833333, 4\]"):
        Case(h_over_dx=0.6, h_wall_ratio=0.8)
    assert Case(h_over_dx=0.6, h_wall_ratio=0.84).h_range[0] > 0.5 * Case(h_over_dx=0.6).dx


@pytest.mark.parametrize("changes", [
    {"h_wall_ratio": 0.8}, {"h_wall_ratio": 1.25, "h_blend": 8.0}, {"h_wall_ratio": 1.5, "ghost": False},
    {"h_wall_ratio": 0.9, "h_blend": 2.0, "jitter": 0.1, "seed": 3, "laplacian": "consistent"},
    {"h_wall_ratio": 1.1, "h_blend": 2.5, "h_over_dx": 1.4, "n": 81, "dt": "auto"},
])
def test_names_hold_the_field_and_are_read_back(changes):
    case = Case(**changes)
    assert case_from_name(case.name()) == case
    assert "_hw" in case.name() and ("_blend" in case.name()) == ("h_blend" in changes)
    assert case.name() != Case(**{k: v for k, v in changes.items() if k not in ("h_wall_ratio", "h_blend")}).name()


def test_constant_h_names_are_unchanged():
    assert Case().name() == "plate_n41_h1.28_ghost1"
    assert Case(h_wall_ratio=1.0).name() == "plate_n41_h1.28_ghost1"
