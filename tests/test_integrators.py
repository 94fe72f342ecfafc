"""The integrator records against independent facts: each scheme's order on the linear ODE, its
stability interval where |R(z)| = 1, its tableau against its compiled loop, and the driver of a
time-dependent right-hand side."""
import math
import re
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import sphstudy
from sphstudy import Case
from sphstudy.running import batch
from sphstudy.sph import spmv
from sphstudy.stepping.amplification import Amplification, Tableau
from sphstudy.stepping.integrators import INTEGRATORS, Integrator, implicit_integrators, integrate
from sphstudy.stepping.runge_kutta import runge_kutta
from sphstudy.common.jit_cache import JITTED_MODULES
from sphstudy.methods.operators import Operator
from sphstudy.running.fixed_problem import build

EXPLICIT = [name for name, record in INTEGRATORS.items() if not record.implicit]
RUNGE_KUTTA = [name for name, record in INTEGRATORS.items() if record.tableau is not None]
EULER_LOOP = INTEGRATORS["euler"].compiled


@pytest.fixture(scope="module")
def system():
    case = Case(n=11, h_over_dx=1.28, ghost=True)
    _, _, op, _ = build(case)
    u0 = np.full(op.A.shape[0], 100.0)
    # u(t) = e^{At} (u0 + A^{-1} b) - A^{-1} b solves du/dt = A u + b exactly.
    steady = spla.spsolve(op.A.tocsc(), -op.b)
    exact = spla.expm_multiply(op.A * 1.0, u0 - steady) + steady
    return op, u0, exact


@pytest.mark.parametrize("name", sorted(INTEGRATORS))
def test_convergence_order(name, system):
    op, u0, exact = system
    errors = []
    for dt in (0.05, 0.025, 0.0125):
        u = integrate(name, op, u0, dt, [int(round(1.0 / dt))]).states[-1]
        errors.append(np.abs(u - exact).max())
    observed = np.log2(errors[1] / errors[2])
    assert observed == pytest.approx(INTEGRATORS[name].order, abs=0.25), errors  # the record's order
    assert errors[2] < 1e-2 * np.abs(exact).max()


def test_snapshots_at_requested_steps(system):
    op, u0, _ = system
    both = integrate("leapfrog", op, u0, 0.01, [30, 100]).states
    alone = integrate("leapfrog", op, u0, 0.01, [30]).states
    np.testing.assert_array_equal(both[0], alone[0])
    assert not np.array_equal(both[0], both[1])


# --- the records ---------------------------------------------------------------------------------

def independent_radius(name, z):
    """Spectral radius of each scheme's step on du/dt = lambda u, z = dt lambda, written here from
    the schemes' definitions (not from the records): the Taylor polynomial of exp for an s-stage
    Runge-Kutta scheme of order s <= 4, the leapfrog's 2 x 2 step matrix by numpy's eigvals."""
    if name == "leapfrog":
        return np.array([np.abs(np.linalg.eigvals([[w / 2, 1], [w * w / 2, 1 + w]])).max()
                         for w in np.atleast_1d(z)])
    order = {"euler": 1, "ssp_rk3": 3, "rk4": 4}[name]
    return np.abs(sum(np.asarray(z, complex) ** k / math.factorial(k) for k in range(order + 1)))


def test_every_explicit_scheme_is_checked_here():
    assert set(EXPLICIT) == {"euler", "leapfrog", "ssp_rk3", "rk4"}


@pytest.mark.parametrize("name", EXPLICIT)
def test_interval_is_where_the_amplification_reaches_one(name):
    """|R(-c)| = 1, |R| < 1 on (-c, 0) and > 1 just beyond -c, with the radius written independently."""
    c = INTEGRATORS[name].interval
    assert independent_radius(name, -c)[()] == pytest.approx(1.0, abs=1e-9)
    assert np.all(independent_radius(name, np.linspace(-c + 1e-6, -1e-6, 1000)) < 1)
    assert np.all(independent_radius(name, -c * (1 + 1e-6)) > 1)


def test_stated_intervals():
    """Euler 2, the leapfrog 1 (half Euler's), SSP-RK3 2.5127, RK4 2.7853."""
    expected = {"euler": 2.0, "leapfrog": 1.0, "ssp_rk3": 2.5127453266, "rk4": 2.7852935634}
    assert {name: INTEGRATORS[name].interval for name in EXPLICIT} == pytest.approx(expected, abs=1e-9)


@pytest.mark.parametrize("name", EXPLICIT)
def test_amplification_is_the_schemes_off_the_real_axis(name):
    """The radius the complex-plane limits search (nonsymmetric.py) is the scheme's, at complex z."""
    rng = np.random.default_rng(3)
    z = rng.uniform(-3, 0.5, 200) + 1j * rng.uniform(-3, 3, 200)
    np.testing.assert_allclose(INTEGRATORS[name].amplification.radius(z), independent_radius(name, z),
                               rtol=1e-12)


@pytest.mark.parametrize("name", RUNGE_KUTTA)
def test_tableau_nodes_and_stability_polynomial(name):
    """The nodes are the schemes' stage times; R's coefficients are 1/k! up to the order (exactly:
    the tableau's entries are fractions)."""
    record = INTEGRATORS[name]
    polynomial = record.tableau.stability_polynomial()
    assert polynomial[: record.order + 1] == tuple(Fraction(1, math.factorial(k))
                                                   for k in range(record.order + 1))
    nodes = {"euler": (0,), "ssp_rk3": (0, 1, Fraction(1, 2)), "rk4": (0, Fraction(1, 2), Fraction(1, 2), 1)}
    assert record.tableau.c == nodes[name]


def test_implicit_integrators_have_no_stability_limit():
    for record in INTEGRATORS.values():
        assert math.isinf(record.interval) == record.implicit
    assert implicit_integrators() == ["crank_nicolson", "backward_euler"]


def test_a_record_refuses_what_it_cannot_be():
    with pytest.raises(ValueError, match="tableau or an amplification"):
        Integrator("heun", order=2, rhs_per_step=2, compiled=EULER_LOOP)
    with pytest.raises(ValueError, match="theta"):
        Integrator("trapezoid", order=2, rhs_per_step=3, theta=0.3)
    with pytest.raises(ValueError, match="do not give both"):
        Integrator("euler2", order=1, rhs_per_step=1, tableau=Tableau(((),), (1,)),
                   amplification=Amplification.of((1, 1)), compiled=EULER_LOOP)
    with pytest.raises(ValueError, match="stages"):
        Integrator("euler3", order=1, rhs_per_step=2, tableau=Tableau(((),), (1,)),
                   compiled=EULER_LOOP)
    with pytest.raises(ValueError, match="sum to 1"):
        Tableau(((), (1,)), ("1/2", "1/3"))
    # R(z) = 1 - z grows from the start on the negative real axis: no stability interval.
    with pytest.raises(ValueError, match="stability interval"):
        Integrator("backwards", order=1, rhs_per_step=1, amplification=Amplification.of((1, -1)),
                   compiled=EULER_LOOP)


def test_cost_model_counts_right_hand_sides_per_step():
    """Stepping RK4 costs four Euler steps and SSP-RK3 three: a right-hand side each stage (the fixed
    costs cancel)."""
    def stepping(integrator):
        one, two = (batch.estimated_seconds(Case(integrator=integrator, dt=0.01, t_end=t))
                    for t in (4.0, 8.0))
        return two - one

    assert stepping("rk4") == pytest.approx(4 * stepping("euler"))
    assert stepping("ssp_rk3") == pytest.approx(3 * stepping("euler"))


def test_every_jitted_module_keys_the_numba_cache():
    """jit_cache.JITTED_MODULES is exactly the package's modules that compile with numba and the
    package modules they import (numba freezes their constants into the compiled code)."""
    from test_imports import MODULES, imported

    package = Path(sphstudy.__file__).parent

    def path_of(module):
        path = package.joinpath(*module.split(".")[1:])
        return (path / "__init__.py") if path.is_dir() else path.with_suffix(".py")

    jitted = {module for module in MODULES if re.search(r"^@njit", path_of(module).read_text(), re.M)}
    sources = jitted.union(*(imported(module) for module in jitted))
    assert set(JITTED_MODULES) == {path_of(module).relative_to(package).as_posix() for module in sources}


# --- runge_kutta: a right-hand side that depends on time -------------------------------------------

def fixed(op):
    """f(t, u, out) = A u + b of a fixed operator, through the compiled loops' own product."""
    return lambda t, u, out: spmv.apply(op.parts, op.b, u, out)


@pytest.mark.parametrize("name", RUNGE_KUTTA)
def test_driver_reproduces_the_compiled_loop_on_a_fixed_operator(name, system):
    op, u0, _ = system
    steps = [7, 40, 100]
    loop = integrate(name, op, u0, 0.01, steps)
    driven = runge_kutta(name, fixed(op), u0, 0.0, 0.01, steps)
    np.testing.assert_allclose(driven.states, loop.states, rtol=1e-13, atol=1e-12)
    assert driven.failed_step == loop.failed_step == 0
    assert driven.overshoot == pytest.approx(loop.overshoot, abs=1e-12)


def rotating(t, u, out):
    """du0/dt = -(1 + t) u0 and (u1, u2) rotating at angular speed 1 + t."""
    rate = 1.0 + t
    out[0] = -rate * u[0]
    out[1] = -rate * u[2]
    out[2] = rate * u[1]


def rotating_exact(t0, t):
    angle = (t - t0) + (t * t - t0 * t0) / 2
    return np.array([np.exp(-angle), np.cos(angle), np.sin(angle)])


@pytest.mark.parametrize("name", RUNGE_KUTTA)
def test_driver_converges_at_the_records_order_on_a_time_dependent_ode(name):
    """From t0 = 0.5 to 1.5: the stages must be taken at their own times to keep the order."""
    t0 = 0.5
    errors = []
    for steps in (10, 20, 40):
        u = runge_kutta(name, rotating, np.array([1.0, 1.0, 0.0]), t0, 1.0 / steps, [steps]).states[-1]
        errors.append(np.abs(u - rotating_exact(t0, t0 + 1.0)).max())
    observed = np.log2(errors[1] / errors[2])
    assert observed == pytest.approx(INTEGRATORS[name].order, abs=0.2), errors


@pytest.mark.parametrize("name", ["leapfrog", "crank_nicolson", "backward_euler"])
def test_driver_refuses_a_scheme_without_tableau(name):
    with pytest.raises(ValueError, match=rf"{name} has no Butcher tableau.*drives euler, rk4, ssp_rk3"):
        runge_kutta(name, rotating, np.ones(3), 0.0, 0.1, [1])


def scalar_operator(lam):
    A = sp.csr_matrix(np.array([[lam]]))
    return Operator(A=A, b=np.zeros(1), neighbours=np.zeros(1, int), parts=spmv.plan(A))


@pytest.mark.parametrize("name", RUNGE_KUTTA)
def test_driver_stops_where_the_compiled_loop_does(name):
    """Above the limit the band check (every CHECK_EVERY steps and at outputs) stops both at the
    same step with the same snapshots; progress is reported after every step done."""
    lam = -50.0
    op = scalar_operator(lam)
    dt = 1.1 * INTEGRATORS[name].interval / abs(lam)  # |u| grows 1.2 to 1.5 times a step
    steps = [3, 50, 400]
    loop = integrate(name, op, np.full(1, 0.01), dt, steps, (-1.0, 1.0), 1e-3)
    seen = []
    driven = runge_kutta(name, fixed(op), np.full(1, 0.01), 0.0, dt, steps, (-1.0, 1.0), 1e-3,
                         seen.append)
    assert 3 < loop.failed_step < 400 and driven.failed_step == loop.failed_step
    assert len(driven.states) == 1 + (driven.failed_step > 50)
    assert driven.failed_step % 8 == 0 or driven.failed_step in steps
    np.testing.assert_allclose(driven.states, loop.states, rtol=1e-12)
    assert driven.overshoot == pytest.approx(loop.overshoot, rel=1e-9)
    assert seen == list(range(1, driven.failed_step))
