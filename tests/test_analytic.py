"""The analytical series: boundary values, initial value, the PDE itself, and SPEC's centre values."""
import numpy as np
import pytest

from sphstudy.analytic import odd_sine_series, plate_temperature, terms_needed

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
