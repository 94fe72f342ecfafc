"""The cost model follows a moving case's own steps and work (``cost``): the step count its run
takes, and a step of Lagrangian SPH (stepped in Python) costs its stages, not a fixed operator's
product (Lagrangian SPH at strain 1e4 was estimated 100 times short)."""
import pytest

from sphstudy import Case, run_case
from sphstudy.cases.cost import (_STEPPED_STAGE_SECONDS, estimated_seconds, step_seconds, steps_estimate,
                           stepped_stage_seconds)
from sphstudy.stepping.integrators import INTEGRATORS


def _couette(**changes):
    return Case(**{"scene": "couette", "n": 21, "alpha": 0.001, "integrator": "rk4", "dt": "auto",
                   **changes})


@pytest.mark.slow
def test_the_step_estimate_is_the_runs_step_count_at_high_strain():
    # Strain 200: the strain per step binds dt, as at 1e4 (4000 steps here, 2e5 there).
    case = _couette(gamma=100.0, t_end=2.0, times=(2.0,))
    assert run_case(case).attrs["n_steps"] == pytest.approx(steps_estimate(case)[0], rel=1e-9)


@pytest.mark.parametrize("scene", ["couette", "cellular"])
def test_a_lagrangian_step_costs_its_stages(scene):
    case = (_couette(gamma=1000.0, t_end=10.0, times=(10.0,)) if scene == "couette"  # strain 1e4
            else Case(scene="cellular", n=64, alpha=0.001, t_end=10.0, times=(10.0,)))
    steps = steps_estimate(case)[0]
    stages = INTEGRATORS[case.integrator].rhs_per_step
    half = case.replace(t_end=5.0, times=(5.0,))  # the fixed costs cancel
    per_step = (estimated_seconds(case) - estimated_seconds(half)) / (steps - steps_estimate(half)[0])
    assert per_step == pytest.approx(stages * stepped_stage_seconds(case), rel=1e-9)
    assert per_step > stages * _STEPPED_STAGE_SECONDS and per_step > 10 * step_seconds(case)


def test_other_steps_keep_their_product_cost():
    # The fixed scenes, the moving grids and the spectral method: no stage cost.
    assert stepped_stage_seconds(Case(n=41)) is None
    assert stepped_stage_seconds(_couette(method="fd", ghost=False, advection="weno5", integrator="ssp_rk3")) is None
    assert stepped_stage_seconds(Case(scene="cellular", method="spectral", n=64)) is None


@pytest.mark.parametrize("changes", [dict(method="fd", advection="weno5"), dict(method="fd", advection="muscl"),
                                     dict(method="spectral"), dict(method="spectral", U0=0.0)],
                         ids=["weno5", "muscl", "spectral", "spectral without flow"])
def test_the_cellular_box_grid_and_modes_count_their_advective_steps(changes):
    # Their CFL limits bind (the WENO5 grid at n = 64 to 2 s was estimated 13 steps and ran 32): the
    # estimate, at the flow's largest speed, is the run's count to within the run's rounding of dt
    # down to a divisor of the output times.
    case = Case(scene="cellular", n=32, t_end=2.0, times=(1.0, 2.0), **changes)
    steps = run_case(case).attrs["n_steps"]
    assert 0.8 * steps <= steps_estimate(case)[0] <= 1.25 * steps
