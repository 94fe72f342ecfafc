"""dt = "accurate": the reference, the candidate steps, and the largest step that passes."""
import numpy as np
import pytest

from sphstudy import Case, CaseError, solve
from sphstudy.stepping.accurate_step import candidates, semi_discrete
from sphstudy.cli import case_from_args, parser
from sphstudy.stepping.integrators import integrate
from sphstudy.cases.names import cli_args
from sphstudy.running.fixed_problem import build
from sphstudy.running.solver import RunFailure
from sphstudy.scenes import SCENES


def test_semi_discrete_matches_the_eigen_decomposition():
    """exp(tA) on the augmented state against V exp(t Lambda) V^T (u0 - u_s) + u_s, u_s = -A^-1 b."""
    case = Case(n=11, Tb=20.0)  # b != 0
    _, _, op, _ = build(case)
    u0 = np.full(op.A.shape[0], case.Ti)
    values, vectors = np.linalg.eigh(op.A.toarray())
    steady = -np.linalg.solve(op.A.toarray(), op.b)
    times = np.array([0.5, 2.0, 3.0])
    expected = np.array([vectors @ (np.exp(t * values) * (vectors.T @ (u0 - steady))) + steady
                         for t in times])
    np.testing.assert_allclose(semi_discrete(op, u0, times), expected, rtol=0, atol=1e-9)


def test_candidates_are_every_decimal_divisor_largest_first():
    found = candidates(1.0, 0.01)
    brute = sorted((1.0 / m for m in range(1, 101) if set(_prime_factors(m)) <= {2, 5}), reverse=True)
    assert found == brute
    assert found[:6] == [1.0, 0.5, 0.25, 0.2, 0.125, 0.1] and found[-1] == 0.01
    assert candidates(1.0, 1 / 125)[-1] == 1 / 125  # a power of 5 at the bound is kept
    assert candidates(1.0, 2.0) == []  # the bound above the largest step: nothing to try


def _prime_factors(m):
    factors, p = [], 2
    while m > 1:
        while m % p == 0:
            factors.append(p)
            m //= p
        p += 1
    return factors


@pytest.mark.parametrize("method", ["sph", "fd"])
@pytest.mark.slow
def test_accurate_dt_is_the_largest_passing_candidate(method):
    """The chosen step's time error is below the space error at every output time, and the next
    larger candidate's is not, with both errors recomputed here from the reference."""
    case = Case(n=21, integrator="crank_nicolson", dt="accurate", t_end=4.0, method=method,
                ghost=method == "sph")
    data = solve(case)
    a = data.attrs
    assert np.all(a["accurate_dt_time_error"] < a["accurate_dt_space_error"])
    lat, _, op, _ = build(case)
    inner = lat.interior
    u0 = SCENES["plate"].initial(case, lat)[inner]
    times = np.array(case.times)
    reference = semi_discrete(op, u0, times)
    exact = np.array([SCENES["plate"].exact(case, lat.x[inner], lat.y[inner], t) for t in times])
    percent = 100.0 / case.Ti
    space = np.abs(reference - exact).max(axis=1) * percent
    np.testing.assert_allclose(space, a["accurate_dt_space_error"], rtol=1e-12)
    ladder = candidates(1.0, a["dt_limit_euler"])
    assert a["dt_used"] == ladder[a["accurate_dt_tried"] - 1] and a["accurate_dt_tried"] > 1
    larger = ladder[a["accurate_dt_tried"] - 2]
    states = integrate("crank_nicolson", op, u0, larger, np.rint(times / larger).astype(np.int64)).states
    assert np.any(np.abs(states - reference).max(axis=1) * percent >= space)
    # The run itself used the chosen step: its error is the space error plus at most the time error.
    total = data.data_vars["max_abs_error"][1]
    assert np.all(total <= a["accurate_dt_space_error"] + a["accurate_dt_time_error"] + 1e-9)


def test_accurate_is_only_for_implicit_integrators():
    with pytest.raises(CaseError, match="dt = 'accurate' with integrator euler"):
        Case(dt="accurate")
    with pytest.raises(CaseError, match="dt = 'fast'"):
        Case(dt="fast", integrator="crank_nicolson")


def test_accurate_round_trips_through_the_command_line():
    case = Case(integrator="backward_euler", dt="accurate")
    assert case_from_args(parser().parse_args(["run", *cli_args(case)])) == case
    assert case.name().endswith("_integrator-backward_euler_dt-accurate")


def test_no_accurate_step_is_a_refusal(monkeypatch):
    import sphstudy.running.fixed_problem

    monkeypatch.setattr(sphstudy.running.fixed_problem, "accurate_dt", lambda *args, **kwargs: None)
    with pytest.raises(RunFailure, match="dt = 'accurate' found no step") as caught:
        solve(Case(n=11, integrator="crank_nicolson", dt="accurate", t_end=1.0))
    assert caught.value.record.attrs["status"] == "refused"
