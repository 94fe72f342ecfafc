"""The scenes' exact series: boundary values, initial value, the PDE itself, and the benchmark's centre values."""

import numpy as np
import pytest

from sphstudy.scenes.analytic import MAX_TERMS as _MAX_TERMS
from sphstudy.scenes.convective_plate import (
    convective_plate_temperature, robin_roots, robin_series, robin_shortest_time, robin_terms_needed,
)
from sphstudy.scenes.disk import bessel_j0_zeros, disk_shortest_time, disk_temperature, disk_terms_needed
from sphstudy.scenes.plate import odd_sine_series, plate_temperature, terms_needed

L, H, ALPHA, TI, TB = 10.0, 10.0, 1.0, 100.0, 0.0


@pytest.mark.parametrize("t, expected", [(1.0, 99.84), (4.0, 71.54), (8.0, 33.38)])
def test_centre_values_from_spec(t, expected):
    centre = plate_temperature(5.0, 5.0, t, L, H, ALPHA, TI, TB)
    assert round(centre, 2) == expected


@pytest.mark.parametrize("t", [1e-4, 0.1, 1.0, 8.0])
def test_edges_at_wall_temperature(t):
    X, Y = np.meshgrid(np.linspace(0, L, 11), np.linspace(0, H, 11))
    T = plate_temperature(X, Y, t, L, H, ALPHA, TI, 5.0)
    for edge in (T[0], T[-1], T[:, 0], T[:, -1]):
        np.testing.assert_allclose(edge, 5.0, atol=1e-12)


def test_initial_value_inside():
    X, Y = np.meshgrid(np.linspace(1.0, 9.0, 9), np.linspace(1.0, 9.0, 9))
    T = plate_temperature(X, Y, 1e-5, L, H, ALPHA, TI, TB)
    np.testing.assert_allclose(T, TI, rtol=1e-9)
    assert np.all(plate_temperature(X, Y, 0.0, L, H, ALPHA, TI, TB) == TI)


@pytest.mark.parametrize("t", [0.2, 1.0, 8.0])
def test_satisfies_heat_equation(t):
    """Central differences in t, x and y: dT/dt = alpha (Txx + Tyy) at sample points, rectangle too."""
    h_plate = 6.0
    d = 1e-3
    for x, y in [(2.0, 1.5), (5.0, 3.0), (8.7, 4.9)]:
        T = lambda xx, yy, tt: plate_temperature(xx, yy, tt, L, h_plate, ALPHA, TI, TB)  # noqa: E731
        dTdt = (T(x, y, t + d) - T(x, y, t - d)) / (2 * d)
        lap = (T(x + d, y, t) + T(x - d, y, t) + T(x, y + d, t) + T(x, y - d, t) - 4 * T(x, y, t)) / d**2
        assert dTdt == pytest.approx(ALPHA * lap, rel=1e-4, abs=1e-4)


def test_term_count_adapts_and_tail_is_round_off():
    assert terms_needed(L, ALPHA, 1.0) < 20 < terms_needed(L, ALPHA, 1e-4)
    x = np.array([0.37 * L])
    for t in (1e-3, 1.0):
        k = terms_needed(L, ALPHA, t)
        next_term = np.exp(-ALPHA * np.pi**2 * (2 * k + 1) ** 2 * t / L**2) / (2 * k + 1)
        assert next_term < 1e-16 * abs(odd_sine_series(x, L, ALPHA, t)[0])


def test_refuses_t_too_close_to_zero():
    with pytest.raises(ValueError, match="too close to 0"):
        odd_sine_series(np.array([1.0]), L, ALPHA, 1e-12)


# ---- Exact solutions of the other scenes: the convective plate and the disk -----------------

EPS = np.finfo(float).eps
# Convective plate: insulated at x = 0 and y = 0, -k dT/dn = hc (T - T_inf) at x = L and y = H.
K_COND, HC, T_INF, H_CONV = 2.0, 0.2, 20.0, 6.0  # Bi_x = hc L / k = 1, Bi_y = hc H / k = 0.6


def convective(x, y, t):
    return convective_plate_temperature(x, y, t, L, H_CONV, ALPHA, TI, T_INF, K_COND, HC)


def finite_volume(n, t, biot, radial):
    """Independent reference: theta(r, t) on [0, 1] with alpha = 1, symmetric at 0, theta = 1 at
    t = 0, -theta' = Bi theta at 1 (Bi = inf: theta = 0); slab or radial (u_t = u_rr + u_r / r).

    n finite volumes, second order in space and exact in time (the eigenvectors of the symmetric
    tridiagonal semi-discrete operator). Returns the cell centres, their values and the value at 0
    extrapolated from an even quadratic through the first two cells.
    """
    from scipy.linalg import eigh_tridiagonal

    faces = np.linspace(0.0, 1.0, n + 1)
    dr = 1.0 / n
    area = faces if radial else np.ones_like(faces)
    volume = (faces[1:] ** 2 - faces[:-1] ** 2) / 2 if radial else np.full(n, dr)
    inner = area[1:-1] / dr
    diag = np.zeros(n)
    diag[:-1] += inner
    diag[1:] += inner
    diag[-1] += area[-1] / (dr / 2 + 1.0 / biot)  # half a cell, then the film resistance 1 / Bi
    w = 1.0 / np.sqrt(volume)
    lam, q = eigh_tridiagonal(diag * w * w, -inner * w[:-1] * w[1:])
    theta = w * (q @ (np.exp(-lam * t) * (q.T @ np.sqrt(volume))))
    return 0.5 * (faces[1:] + faces[:-1]), theta, (9 * theta[0] - theta[1]) / 8


@pytest.mark.parametrize("biot", [0.01, 1.0, 100.0])
def test_robin_roots_in_brackets_and_to_round_off(biot):
    from scipy.optimize import brentq

    beta = robin_roots(biot, 40)
    n = np.arange(40)
    assert np.all((beta > n * np.pi) & (beta < n * np.pi + np.pi / 2))
    # beta tan beta = Bi to round-off of beta (the residual's condition number grows as beta^2 / Bi).
    residual = np.abs(beta * np.tan(beta) - biot) / biot
    assert np.all(residual <= np.maximum(1e-13, 8 * EPS * (1 + beta**2 / biot + biot)))
    assert residual[0] < 1e-13
    # An independent root finder on the pole-free form, bracket by bracket.
    f = lambda b: b * np.sin(b) - biot * np.cos(b)  # noqa: E731
    ref = [brentq(f, k * np.pi, k * np.pi + np.pi / 2, xtol=1e-300, rtol=4 * EPS) for k in n]
    np.testing.assert_allclose(beta, ref, rtol=1e-14, atol=0)


def test_robin_first_roots_published():
    # Carslaw & Jaeger; Incropera's Table 5.1 (four decimals).
    assert robin_roots(1.0, 1)[0] == pytest.approx(0.8603335890193798, rel=3e-16)
    assert round(robin_roots(0.1, 1)[0], 4) == 0.3111
    assert round(robin_roots(10.0, 1)[0], 4) == 1.4289
    with pytest.raises(ValueError, match="Bi"):
        robin_roots(0.0, 3)


def test_robin_series_initially_one():
    x = np.linspace(0.0, 0.9 * L, 10)
    np.testing.assert_allclose(robin_series(x, L, ALPHA, 1e-4 * L**2 / ALPHA, 1.0), 1.0, rtol=1e-9)
    assert np.all(robin_series(np.linspace(0.0, L, 5), L, ALPHA, 0.0, 1.0) == 1.0)
    X, Y = np.meshgrid(np.linspace(0.0, 0.9 * L, 5), np.linspace(0.0, 0.9 * H_CONV, 5))
    T = convective(X, Y, 1e-3)
    np.testing.assert_allclose(T, TI, rtol=1e-9)


@pytest.mark.parametrize("t", [1.0, 10.0, 100.0])  # 0.01, 0.1, 1 L^2 / alpha
def test_convective_plate_edge_conditions(t):
    """One-sided second-order differences from inside: dT/dn = 0 on x = 0, y = 0 and
    -k dT/dn = hc (T - T_inf) on x = L, y = H."""
    h_plate, d = H_CONV, 1e-4
    T = lambda xx, yy: convective(xx, yy, t)  # noqa: E731
    s = np.linspace(0.0, 1.0, 7)
    for edge, inward in [((0 * s, s * h_plate), (d, 0.0)), ((s * L, 0 * s), (0.0, d))]:
        (x, y), (dx, dy) = edge, inward
        grad = (-3 * T(x, y) + 4 * T(x + dx, y + dy) - T(x + 2 * dx, y + 2 * dy)) / (2 * d)
        np.testing.assert_allclose(grad, 0.0, atol=1e-7 * (TI - T_INF) / L)
    for edge, inward in [((L + 0 * s, s * h_plate), (-d, 0.0)), ((s * L, h_plate + 0 * s), (0.0, -d))]:
        (x, y), (dx, dy) = edge, inward
        outward_grad = (3 * T(x, y) - 4 * T(x + dx, y + dy) + T(x + 2 * dx, y + 2 * dy)) / (2 * d)
        np.testing.assert_allclose(-K_COND * outward_grad, HC * (T(x, y) - T_INF),
                                   rtol=1e-6, atol=1e-6 * HC * (TI - T_INF))


@pytest.mark.parametrize("t", [0.5, 5.0, 40.0])
def test_convective_plate_satisfies_heat_equation(t):
    d = 1e-3
    T = convective
    for x, y in [(0.5, 1.5), (5.0, 3.0), (9.7, 5.9)]:
        dTdt = (T(x, y, t + d) - T(x, y, t - d)) / (2 * d)
        lap = (T(x + d, y, t) + T(x - d, y, t) + T(x, y + d, t) + T(x, y - d, t) - 4 * T(x, y, t)) / d**2
        assert dTdt == pytest.approx(ALPHA * lap, rel=1e-4, abs=1e-4)


@pytest.mark.parametrize("t", [0.5, 5.0, 50.0])
def test_robin_tends_to_dirichlet_for_huge_biot(t):
    """Bi -> inf is the plate held at T_inf; the insulated edge is its symmetry line, so
    X(x) on [0, L] is the odd-sine series on [0, 2L] at x + L."""
    x = np.linspace(0.0, L, 11)
    np.testing.assert_allclose(robin_series(x, L, ALPHA, t, 1e6), odd_sine_series(x + L, 2 * L, ALPHA, t),
                               atol=1e-5)


def test_robin_small_biot_decays_at_biot_alpha_over_L2():
    """Lumped limit: for Bi << 1 the slab cools uniformly at the rate Bi alpha / L^2 (beta_0^2 ~ Bi)."""
    biot = 1e-4
    t1, t2 = L**2 / ALPHA, 3 * L**2 / ALPHA
    x = np.array([0.0, 0.5 * L, L])
    rate = -np.log(robin_series(x, L, ALPHA, t2, biot) / robin_series(x, L, ALPHA, t1, biot)) / (t2 - t1)
    np.testing.assert_allclose(rate, biot * ALPHA / L**2, rtol=1e-3)


@pytest.mark.parametrize("biot", [0.3, 2.0])
@pytest.mark.parametrize("t", [0.05, 0.2, 1.0])
def test_robin_series_against_finite_volumes(biot, t):
    """The slab's series (coefficients included) against an independent finite-volume solution."""
    xc, theta, fine = finite_volume(400, t, biot, False)
    centre = (4 * fine - finite_volume(200, t, biot, False)[2]) / 3  # Richardson: fourth order
    assert robin_series(0.0, 1.0, 1.0, t, biot) == pytest.approx(centre, abs=1e-8)
    np.testing.assert_allclose(robin_series(xc * L, L, ALPHA, t * L**2 / ALPHA, biot), theta, atol=1e-4)


def test_robin_term_count_adapts_tail_is_round_off_and_refuses_t_near_zero():
    assert robin_terms_needed(L, ALPHA, 10.0) < 20 < robin_terms_needed(L, ALPHA, 1e-3)
    x = np.array([0.0, 0.63 * L, L])
    for biot in (0.01, 1.0, 100.0):
        for t in (1e-3, 1.0, 100.0):
            count = robin_terms_needed(L, ALPHA, t)
            b = robin_roots(biot, count + 1)[-1]  # the first omitted term
            next_term = 4 * np.sin(b) / (2 * b + np.sin(2 * b)) * np.exp(-b**2 * ALPHA * t / L**2)
            assert np.all(abs(next_term) < 1e-16 * robin_series(x, L, ALPHA, t, biot))
    shortest = robin_shortest_time(L, ALPHA)
    assert robin_terms_needed(L, ALPHA, shortest) <= _MAX_TERMS
    with pytest.raises(ValueError, match="too close to 0"):
        robin_series(np.array([1.0]), L, ALPHA, shortest / 2, 1.0)
    with pytest.raises(ValueError, match="t >= 0"):
        robin_series(np.array([1.0]), L, ALPHA, -1.0, 1.0)


R_DISK, CX, CY = 5.0, 2.0, -1.0


def test_bessel_zeros_and_the_term_count_bound():
    from scipy.special import j1, jn_zeros

    lam = bessel_j0_zeros(3000)
    np.testing.assert_allclose(lam, jn_zeros(0, 3000), rtol=1e-14, atol=0)
    assert lam[0] == pytest.approx(2.404825557695773, rel=3e-16)
    # What disk_terms_needed relies on: lambda_n > (n - 1/4) pi, coefficients falling in size.
    assert np.all(lam > np.pi * (np.arange(1, 3001) - 0.25))
    assert np.all(np.diff(np.abs(2 / (lam * j1(lam)))) < 0)


def test_disk_initially_ti_inside():
    r, phi = np.meshgrid(np.linspace(0.0, 0.9 * R_DISK, 7), np.linspace(0.0, 2 * np.pi, 5))
    x, y = CX + r * np.cos(phi), CY + r * np.sin(phi)
    T = disk_temperature(x, y, 1e-5 * R_DISK**2 / ALPHA, CX, CY, R_DISK, ALPHA, TI, 5.0)
    np.testing.assert_allclose(T, TI, rtol=1e-9)
    at_zero = disk_temperature(np.array([CX, CX + R_DISK, CX + 6.0]), np.full(3, CY), 0.0,
                               CX, CY, R_DISK, ALPHA, TI, 5.0)
    assert list(at_zero) == [TI, 5.0, 5.0]


@pytest.mark.parametrize("t", [1e-3, 0.25, 2.5, 25.0])
def test_disk_circle_at_tb(t):
    # Points exactly on the circle in floating point (3-4-5), so the series itself is summed there.
    dx = np.array([R_DISK, -R_DISK, 0.0, 0.0, 3.0, -3.0, 4.0])
    dy = np.array([0.0, 0.0, R_DISK, -R_DISK, 4.0, -4.0, -3.0])
    assert np.all(np.hypot(dx, dy) == R_DISK)
    T = disk_temperature(CX + dx, CY + dy, t, CX, CY, R_DISK, ALPHA, TI, 5.0)
    np.testing.assert_allclose(T, 5.0, atol=1e-12 * (TI - 5.0))
    assert disk_temperature(CX + 6.0, CY, t, CX, CY, R_DISK, ALPHA, TI, 5.0) == 5.0


@pytest.mark.parametrize("t", [0.2, 2.0, 10.0])
def test_disk_satisfies_heat_equation(t):
    d = 1e-3
    T = lambda xx, yy, tt: disk_temperature(xx, yy, tt, CX, CY, R_DISK, ALPHA, TI, TB)  # noqa: E731
    for x, y in [(CX, CY), (CX + 1.3, CY - 2.1), (CX - 3.0, CY + 3.5)]:
        dTdt = (T(x, y, t + d) - T(x, y, t - d)) / (2 * d)
        lap = (T(x + d, y, t) + T(x - d, y, t) + T(x, y + d, t) + T(x, y - d, t) - 4 * T(x, y, t)) / d**2
        assert dTdt == pytest.approx(ALPHA * lap, rel=1e-4, abs=1e-4)


@pytest.mark.parametrize("t", [0.05, 0.2, 1.0])
def test_disk_against_finite_volumes(t):
    """The series (coefficients included) against an independent radial finite-volume solution."""
    rc, theta, fine = finite_volume(400, t, np.inf, True)
    centre = (4 * fine - finite_volume(200, t, np.inf, True)[2]) / 3  # Richardson: fourth order
    tt = t * R_DISK**2 / ALPHA
    assert (disk_temperature(CX, CY, tt, CX, CY, R_DISK, ALPHA, TI, TB) - TB) / (TI - TB) == \
        pytest.approx(centre, abs=1e-8)
    T = disk_temperature(CX + rc * R_DISK * 0.6, CY + rc * R_DISK * 0.8, tt, CX, CY, R_DISK, ALPHA, TI, TB)
    np.testing.assert_allclose((T - TB) / (TI - TB), theta, atol=1e-4)


def test_disk_long_time_is_the_first_mode():
    # lambda_1 and J1(lambda_1) from Abramowitz & Stegun, Table 9.5.
    lam1, j1_lam1 = 2.404825557695773, 0.5191474973
    t = R_DISK**2 / ALPHA  # the second mode is exp(-(lambda_2^2 - lambda_1^2)) ~ 2e-11 of the first
    centre = disk_temperature(CX, CY, t, CX, CY, R_DISK, ALPHA, 1.0, 0.0)
    assert centre == pytest.approx(2 / (lam1 * j1_lam1) * np.exp(-lam1**2), rel=1e-9)


def test_disk_term_count_adapts_tail_is_round_off_and_refuses_t_near_zero():
    from scipy.special import j1

    assert disk_terms_needed(R_DISK, ALPHA, 10.0) < 10 < disk_terms_needed(R_DISK, ALPHA, 1e-3)
    for t in (1e-3, 1.0, 100.0):
        count = disk_terms_needed(R_DISK, ALPHA, t)
        lam = bessel_j0_zeros(count + 1)[-1]  # the first omitted term
        next_term = 2 / (lam * j1(lam)) * np.exp(-lam**2 * ALPHA * t / R_DISK**2)
        assert abs(next_term) < 1e-16 * disk_temperature(CX, CY, t, CX, CY, R_DISK, ALPHA, 1.0, 0.0)
    shortest = disk_shortest_time(R_DISK, ALPHA)
    assert disk_terms_needed(R_DISK, ALPHA, shortest) <= _MAX_TERMS
    with pytest.raises(ValueError, match="too close to 0"):
        disk_temperature(np.array([CX]), np.array([CY]), shortest / 2, CX, CY, R_DISK, ALPHA, TI, TB)
