"""The one case driver (running/driver.py) and the seam for motion: the driver's dispatch on a
problem's declarations (band tolerance from ``monotone``, one refusal slack, one failure record
for every kind of failure, one non-finite check), and the neighbour search a scene's motion
chooses (the general displacement list against the row stencil of rigid rows, to 1e-12)."""
import dataclasses
import math

import numpy as np
import pytest

from sphstudy import Case
from sphstudy.common.progress import Progress
from sphstudy.files.netcdf import CaseData
from sphstudy.running import carried_particles, driver, moving_particles
from sphstudy.running.outcome import RunFailure
from sphstudy.running.solver import problem_kind, solve
from sphstudy.scenes import SCENES
from sphstudy.stepping.loops import Integration

COUETTE = SCENES["couette"]


class AnyMotionCouette(type(COUETTE)):
    """The channel declared as a closed-form motion whose rows need not move rigidly: the general
    neighbour path (a displacement list) instead of the row stencil."""

    def motion(self, case):
        return dataclasses.replace(super().motion(case), rigid_rows=False)


@pytest.mark.parametrize("laplacian", ["brookshaw", "consistent"])
def test_the_general_neighbour_path_runs_the_channel_as_the_row_stencil(laplacian):
    """MovingHeat over a displacement list, chosen from the declaration alone, gives the row
    stencil's right-hand side at any strain and the same short run, to 1e-12."""
    case = Case(scene="couette", alpha=0.01, t_end=1.0, times=[0.5, 1.0], dt="auto", laplacian=laplacian)
    rows = moving_particles.Lagrangian(case, COUETTE)
    general = moving_particles.Lagrangian(case, AnyMotionCouette())
    assert type(rows.heat).__name__ == "ShearedRowsHeat" and type(general.heat).__name__ == "MovingHeat"
    u = np.random.default_rng(5).uniform(0.0, 100.0, rows.u0.size)
    for t in (0.0, 0.37, 1.5, 7.3, 2.0):  # back in time too: the list follows any displacement
        a, b = np.empty_like(u), np.empty_like(u)
        rows.f(t, u, a)
        general.f(t, u, b)
        assert np.abs(a - b).max() <= 1e-12 * np.abs(a).max(), t
    assert general.heat.neighbours.rebuilds >= 3  # the strains moved the particles beyond the skin
    steps = np.array([10, 20])
    first, second = (p.integrate("rk4", 0.05, steps, (-np.inf, np.inf), np.inf, lambda s: None)
                     for p in (rows, general))
    assert np.abs(first.states - second.states).max() <= 1e-12 * np.abs(first.states).max()


def test_a_scene_declares_how_its_material_moves():
    """The channel: rigid rows in closed form at the shear rate, periodic in x; the cellular box:
    positions carried by the flow, periodic in both; a fixed scene: none. The problem follows."""
    channel = Case(scene="couette", alpha=0.01, t_end=1.0, times=[0.5, 1.0])
    box = Case(scene="cellular")
    assert COUETTE.motion(channel) == type(COUETTE.motion(channel))(
        carried=False, rigid_rows=True, rate=channel.gamma, period=(channel.Lx, math.inf))
    cellular = SCENES["cellular"].motion(box)
    assert cellular.carried and not cellular.rigid_rows and cellular.period == (box.L, box.L)
    assert SCENES["plate"].motion(Case()) is None
    assert problem_kind(box, SCENES["cellular"]) is carried_particles.FlowParticles
    assert problem_kind(channel, COUETTE) is moving_particles.Lagrangian


class Scripted:
    """A problem for the driver whose run is given: it records the tolerance it was handed."""

    monotone = True
    overshoot = 0.0
    limit = 0.1
    breakdown = None
    accuracy = {}
    implicit = ()
    breakdowns = (ArithmeticError,)
    handed = None

    @staticmethod
    def load():
        pass

    def __init__(self, case, scene):
        self.case, self.scene = case, scene
        self.attrs = {"n_particles": 1}
        self.limits = {"dt_limit": type(self).limit}

    def accurate(self, case):
        raise driver.Refusal("refused: none")

    def dt_without_limit(self, case):
        raise AssertionError("a limit is given")

    def warm_up(self, stepped):
        pass

    def step(self, stepped, band, tolerance, progress):
        type(self).handed = tolerance
        if self.breakdown is not None:
            error = ArithmeticError("the moments broke")
            error.t = self.breakdown
            raise error
        states = np.zeros((len(self.case.times), 1))
        return stepped, Integration(states, 0, self.overshoot), {}

    def record(self, case, states, attrs):
        return CaseData({"T": (("time", "y", "x"), states.reshape(-1, 1, 1), {})},
                        {"x_position": (("y", "x"), np.zeros((1, 1)), {})}, attrs)

    def diagnostics(self, case, states):
        return {}


def scripted(**declared):
    return type("Declared", (Scripted,), declared)


@pytest.mark.parametrize("monotone, dt, fraction", [
    (True, 0.05, driver.BAND_TOLERANCE),  # monotone: the tight band
    (False, 0.05, driver.LOOSE_BAND_TOLERANCE),  # may overshoot legally within its limit
    (False, 0.2, driver.BAND_TOLERANCE),  # above its limit (allow_unstable): the tight band again
])
def test_the_band_tolerance_follows_the_problems_monotone_declaration(monotone, dt, fraction):
    kind = scripted(monotone=monotone)
    case = Case(n=11, t_end=1.0, times=(1.0,), dt=dt, allow_unstable=True)  # band [0, 100]
    data = driver.drive(case, kind, Progress())
    assert data.attrs["status"] == "completed"
    assert kind.handed == pytest.approx(fraction * 100.0, rel=1e-15)


def test_one_refusal_slack_for_every_problem():
    """A dt a round-off above the limit is run; one beyond the slack is refused, with the record."""
    case = Case(n=11, t_end=1.0, times=(1.0,), dt=0.1)
    assert driver.drive(case, scripted(limit=0.1 / (1 + 1e-13)), Progress()).attrs["status"] == "completed"
    with pytest.raises(RunFailure, match="exceeds") as refused:
        driver.drive(case, scripted(limit=0.1 / (1 + 1e-9)), Progress())
    record = refused.value.record.attrs
    assert record["status"] == "refused" and record["dt_used"] == 0.1 and record["n_steps"] == 10


def test_a_breakdown_record_carries_the_step_and_its_dt():
    case = Case(n=11, t_end=1.0, times=(1.0,), dt=0.1)
    with pytest.raises(RunFailure, match="the moments broke") as broken:
        driver.drive(case, scripted(breakdown=0.35), Progress())
    record = broken.value.record.attrs
    assert record["status"] == "unstable" and record["failed_step"] == 4 and record["failed_time"] == 0.35
    assert record["dt_used"] == 0.1 and record["n_steps"] == 10


def test_the_refusals_of_fixed_and_moving_cases_name_the_same_remedies():
    """Both name the limit, dt = auto and allow_unstable; only the fixed one offers an implicit
    integrator (a moving case steps with Runge-Kutta stages)."""
    messages = {}
    for name, case in {"fixed": Case(n=41, dt=0.1, t_end=1.0, times=(1.0,)),
                       "moving": Case(scene="couette", n=41, alpha=0.1, c0y=0.0, integrator="euler",
                                      t_end=2.0, times=[2.0], dt=2.0)}.items():
        with pytest.raises(RunFailure) as refused:
            solve(case)
        record = refused.value.record.attrs
        messages[name] = str(refused.value)
        assert record["status"] == "refused" and f"{record['dt_limit']:.6g}" in messages[name]
        assert "dt = auto takes" in messages[name] and "allow_unstable" in messages[name]
    assert "crank_nicolson" in messages["fixed"] and "implicit" not in messages["moving"]


def test_non_finite_values_count_only_where_the_grid_holds_a_particle():
    """NaN at a site no particle occupies (at that output time) is no failure; anywhere else it is."""
    x = np.array([[[0.0, np.nan]], [[np.nan, 1.0]]])  # (time, y, x): one site occupied per time
    T = np.where(np.isfinite(x), 1.0, np.nan)
    data = CaseData({"T": (("time", "y", "x"), T, {}), "rms_error": ("time", np.ones(2), {})},
                    {"x_position": (("time", "y", "x"), x, {}), "y_position": (("y", "x"), np.zeros((1, 2)), {})},
                    {})
    assert driver.non_finite(data) == []
    T[0, 0, 0] = np.inf
    data.data_vars["rms_error"][1][1] = np.nan
    assert driver.non_finite(data) == ["T", "rms_error"]
