"""Each integrator against the exact solution of the linear ODE, at its order of accuracy."""
import numpy as np
import pytest
import scipy.sparse.linalg as spla

from sphstudy import Case
from sphstudy.integrators import INTEGRATORS, integrate
from sphstudy.solver import build

ORDER = {"euler": 1, "leapfrog": 2, "rk4": 4, "crank_nicolson": 2, "backward_euler": 1}


@pytest.fixture(scope="module")
def system():
    case = Case(n=11, h_over_dx=1.28, ghost=True)
    _, _, op, _ = build(case)
    u0 = np.full(op.A.shape[0], 100.0)
    # u(t) = e^{At} (u0 + A^{-1} b) - A^{-1} b solves du/dt = A u + b exactly.
    steady = spla.spsolve(op.A.tocsc(), -op.b)
    exact = spla.expm_multiply(op.A * 1.0, u0 - steady) + steady
    return op, u0, exact


def test_every_integrator_has_an_order():
    assert set(ORDER) == set(INTEGRATORS)


@pytest.mark.parametrize("name", sorted(ORDER))
def test_convergence_order(name, system):
    op, u0, exact = system
    errors = []
    for dt in (0.05, 0.025, 0.0125):
        u = integrate(name, op, u0, dt, [int(round(1.0 / dt))]).states[-1]
        errors.append(np.abs(u - exact).max())
    observed = np.log2(errors[1] / errors[2])
    assert observed == pytest.approx(ORDER[name], abs=0.25), errors
    assert errors[2] < 1e-2 * np.abs(exact).max()


def test_snapshots_at_requested_steps(system):
    op, u0, _ = system
    both = integrate("leapfrog", op, u0, 0.01, [30, 100]).states
    alone = integrate("leapfrog", op, u0, 0.01, [30]).states
    np.testing.assert_array_equal(both[0], alone[0])
    assert not np.array_equal(both[0], both[1])
