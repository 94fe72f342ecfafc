"""Whole cases: the error floor predicted by the lattice factor, reproducibility, error definitions."""
import numpy as np
import pytest

from sphstudy import Case, run_case
from sphstudy.study.lattice_factor import lattice_factor_error


@pytest.mark.slow
@pytest.mark.parametrize("h_over_dx", [0.9, 1.4])
def test_error_floor_set_by_lattice_factor(h_over_dx):
    """With ghosts the operator acts like S alpha Laplacian on smooth fields, so as n grows the centre
    error tends to (T(alpha) - T(S alpha)) / Ti at the centre, not to zero."""
    t = 8.0
    predicted = lattice_factor_error(Case(h_over_dx=h_over_dx), t)
    gaps = []
    for n in (41, 81, 161):
        ds = run_case(Case(n=n, h_over_dx=h_over_dx, ghost=True, times=(t,), t_end=t))
        gaps.append(abs(float(ds.centre_error[-1]) - predicted))
    assert abs(predicted) > 0.5  # the floor is large enough to tell apart from discretisation error
    assert gaps[2] < gaps[0] and gaps[2] < 0.05 * abs(predicted), (predicted, gaps)


@pytest.mark.slow
def test_rerun_is_bit_identical():
    case = Case(n=21, h_over_dx=1.28, ghost=True, t_end=2.0)
    first, second = run_case(case), run_case(case)
    for name in ("T", "error", "centre_error"):
        np.testing.assert_array_equal(first[name].values, second[name].values)


@pytest.mark.parametrize("n", [20, 21])
def test_error_definitions(n):
    ds = run_case(Case(n=n, h_over_dx=1.2, ghost=False, t_end=1.0))
    e = ((ds.T_exact - ds.T) / 100.0 * 100.0).values
    np.testing.assert_allclose(ds.error.values, e)
    inside = e[:, 1:-1, 1:-1]
    np.testing.assert_allclose(ds.max_abs_error, np.abs(inside).max(axis=(1, 2)))
    np.testing.assert_allclose(ds.rms_error, np.sqrt((inside**2).mean(axis=(1, 2))))
    mid = [n // 2] if n % 2 else [n // 2 - 1, n // 2]
    np.testing.assert_allclose(ds.centre_error, e[:, mid][:, :, mid].mean(axis=(1, 2)))
    # Edge particles stay at Tb; the field is symmetric under the plate's reflections.
    assert np.all(ds.T.values[:, 0, :] == 0) and np.all(ds.T.values[:, :, -1] == 0)
    T = ds.T.values[-1]
    np.testing.assert_allclose(T, T[::-1, :], atol=1e-10)
    np.testing.assert_allclose(T, T.T, atol=1e-10)


def test_rectangle_and_wall_temperature():
    """A 10 x 5 cm plate with Tb = 20: centre error small, fields on the right grid."""
    ds = run_case(Case(n=41, H=5.0, Tb=20.0, t_end=1.0))
    assert ds.sizes["x"] == 41 and ds.sizes["y"] == 21
    assert float(ds.y.max()) == 5.0
    assert abs(float(ds.centre_error[-1])) < 1.0
    assert np.all(ds.T.values[:, -1, :] == 20.0)


@pytest.mark.slow
def test_attributes_carry_parameters_and_limits():
    case = Case(n=21, t_end=1.0)
    ds = run_case(case)
    for name, value in case.parameters().items():
        stored = ds.attrs[name]
        assert np.all(np.asarray(stored) == np.asarray(value, dtype=type(np.asarray(stored).flat[0])))
    assert ds.attrs["dt_limit_euler"] == pytest.approx(2 / ds.attrs["lambda_max"])
    assert ds.attrs["dt_limit_monaghan_cleary"] == pytest.approx(0.15 * case.h**2)
    assert ds.attrs["lambda_slowest"] == pytest.approx(ds.attrs["lambda_slowest_exact"], rel=0.05)
    assert ds.attrs["solve_seconds"] > 0 and ds.attrs["build_seconds"] > 0
    assert ds.attrs["neighbours_max"] == 20 and ds.attrs["Conventions"] == "CF-1.11"
