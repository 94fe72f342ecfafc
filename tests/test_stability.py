"""Stability: exact limits as properties, refusal, blow-up detection, failure records, dt = auto."""
import subprocess
import sys

import numpy as np
import pytest

import scipy.sparse as sp
import xarray as xr
from hypothesis import given, settings, strategies as st

from sphstudy import Case, CaseError, run_case
from sphstudy.methods import stability
from sphstudy.cli import FAILED, case_from_args, parser
from sphstudy.stepping.integrators import INTEGRATORS, integrate
from sphstudy.sph.kernels import KERNELS
from sphstudy.cases.names import cli_args
from sphstudy.methods.operators import Operator
from sphstudy.sph.particles import lattice
from sphstudy.running.fixed_problem import build
from sphstudy.running.solver import RunFailure
from sphstudy.sph import spmv

EXPLICIT = [name for name, record in INTEGRATORS.items() if not record.implicit]


def scalar_operator(lam):
    A = sp.csr_matrix(np.array([[lam]]))
    return Operator(A=A, b=np.zeros(1), neighbours=np.zeros(1, int), parts=spmv.plan(A))


@pytest.mark.parametrize("name", EXPLICIT)
def test_limit_on_a_single_mode(name):
    """du/dt = lambda u: bounded at 0.99 of the stated limit, growing at 1.01 of it."""
    lam = -50.0
    limit = stability.dt_limit(name, abs(lam))
    for fraction, grows in ((0.99, False), (1.01, True)):
        u = integrate(name, scalar_operator(lam), np.ones(1), fraction * limit, [20000]).states[-1, 0]
        assert (not abs(u) <= 1e3) == grows, (fraction, u)  # overflow to inf / nan counts as growth


def test_leapfrog_amplification_matrix_matches_derivation():
    """The spectral radius of [[g/2, 1], [g^2/2, 1 + g]] crosses 1 at g = -1 (the stated limit)."""
    radius = lambda g: np.abs(np.linalg.eigvals([[g / 2, 1], [g * g / 2, 1 + g]])).max()  # noqa: E731
    assert all(radius(g) <= 1 + 1e-12 for g in np.linspace(-0.999, 0, 50))
    assert all(radius(g) > 1 for g in np.linspace(-1.001, -1.9, 50))
    # and the integrator realises that matrix: two steps of leapfrog on du/dt = lambda u
    g, lam = -0.7, -10.0
    states = integrate("leapfrog", scalar_operator(lam), np.ones(1), g / lam, [1, 2]).states[:, 0]
    half0 = 1 + g / 2
    F1 = half0 + g / 2 * 1
    half1 = half0 + g * F1
    assert states[0] == pytest.approx(F1) and states[1] == pytest.approx(half1 + g / 2 * F1)


@settings(max_examples=12, deadline=None)
@given(n=st.integers(9, 17), h_over_dx=st.floats(0.7, 2.5), ghost=st.booleans(),
       name=st.sampled_from(EXPLICIT))
def test_exact_limit_separates_bounded_from_growing(n, h_over_dx, ghost, name):
    case = Case(n=n, h_over_dx=h_over_dx, ghost=ghost, integrator=name)
    lat, _, op, _ = build(case)
    limit = stability.analyse(op, lat, case)["dt_limit"]
    u0 = np.full(op.A.shape[0], 100.0)
    steady = sp.linalg.spsolve(op.A.tocsc(), -op.b)
    start = np.abs(u0 - steady).max()
    bounded = integrate(name, op, u0, 0.95 * limit, [3000]).states[-1]
    growing = integrate(name, op, u0, 1.05 * limit, [3000]).states[-1]
    assert np.abs(bounded - steady).max() <= 2 * start
    assert not np.all(np.abs(growing - steady) < 1e3 * start)


# h/dx must exceed 1 / the kernel's support factor (0.5): below, no particle has a neighbour.
SMALLEST_H = 1.0 / KERNELS["cubic_spline"].support_factor


@settings(max_examples=40, deadline=None)
@given(n=st.integers(-10, 2) | st.floats(3.1, 50.5), h=st.floats(-5, SMALLEST_H) | st.floats(8.01, 100))
def test_bad_n_and_h_are_named(n, h):
    with pytest.raises(CaseError, match=r"^n\b"):
        Case(n=n)
    with pytest.raises(CaseError, match=r"^h_over_dx\b"):
        Case(h_over_dx=h)


@settings(max_examples=40, deadline=None)
@given(n=st.integers(3, 400), h=st.floats(np.nextafter(SMALLEST_H, 1.0), 8.0, exclude_min=True),
       ghost=st.booleans(),
       dt=st.sampled_from([0.001, 0.002, 0.0005, 0.01, "auto"]), jitter=st.floats(0, 0.49))
def test_valid_cases_round_trip_through_the_cli(n, h, ghost, dt, jitter):
    case = Case(n=n, h_over_dx=h, ghost=ghost, dt=dt, jitter=jitter)
    assert case_from_args(parser().parse_args(["run", *cli_args(case)])) == case
    assert case.replace(h_over_dx=np.nextafter(h, 0.0)).name() != case.name()


def test_refusal_names_both_limits_and_suggests_remedies():
    case = Case(n=81, dt=0.01, t_end=1.0)  # Euler limit here is about 0.0089 s
    with pytest.raises(RunFailure) as caught:
        run_case(case)
    record = caught.value.record
    message = str(caught.value)
    assert record.attrs["status"] == "refused" and not record.data_vars
    assert f"{record.attrs['dt_limit']:.6g}" in message
    assert f"{record.attrs['dt_limit_monaghan_cleary']:.6g}" in message
    assert "crank_nicolson" in message and "allow_unstable" in message and "auto" in message
    assert record.attrs["dt_limit"] < 0.01


@pytest.mark.slow
def test_unstable_run_is_stopped_and_recorded(tmp_path):
    probe = Case(n=21, t_end=1.0)
    lat, _, op, _ = build(probe)
    limit = stability.analyse(op, lat, probe)["dt_limit_euler"]
    case = Case(n=21, dt="auto", dt_fraction=1.2, allow_unstable=True, t_end=4.0)
    with pytest.raises(RunFailure) as caught:
        run_case(case)
    attrs = caught.value.record.attrs
    assert attrs["status"] == "unstable" and 0 < attrs["failed_step"] < attrs["n_steps"]
    assert attrs["failed_time"] == pytest.approx(attrs["failed_step"] * attrs["dt_used"])
    assert attrs["dt_used"] > limit and attrs["allow_unstable"] == 1
    out = tmp_path / "case.nc"
    command = [sys.executable, "-m", "sphstudy", "run", *cli_args(case), "-o", str(out)]
    assert subprocess.run(command, capture_output=True).returncode == FAILED and not out.exists()
    assert subprocess.run(command + ["--record-failure"], capture_output=True).returncode == 0
    with xr.open_dataset(out) as ds:
        assert ds.attrs["status"] == "unstable" and "T" not in ds


@pytest.mark.parametrize("name", EXPLICIT)
@pytest.mark.slow
def test_auto_dt_is_a_safe_divisor_of_the_outputs(name):
    case = Case(n=21, integrator=name, dt="auto", dt_fraction=0.8, t_end=2.0, times=(0.5,))
    ds = run_case(case)
    dt = ds.attrs["dt_used"]
    assert dt <= 0.8 * ds.attrs["dt_limit"]
    steps = [t / dt for t in ds.time.values]
    assert all(abs(s - round(s)) < 1e-9 for s in steps)
    assert 0.5 / (round(steps[0]) - 1) > 0.8 * ds.attrs["dt_limit"]  # the next larger divisor is too big
    assert ds.attrs["status"] == "completed" and ds.attrs["max_overshoot"] < 1e-9
    with pytest.raises(CaseError, match="^dt"):
        run_case(Case(n=11, integrator="backward_euler", dt="auto", t_end=1.0))


def test_jitter_is_seeded_bounded_and_keeps_edges():
    a, b, c = lattice(10, 10, 21, 0.25, 1), lattice(10, 10, 21, 0.25, 1), lattice(10, 10, 21, 0.25, 2)
    regular = lattice(10, 10, 21)
    assert np.array_equal(a.x, b.x) and not np.array_equal(a.x, c.x)
    shift = np.maximum(np.abs(a.x - regular.x), np.abs(a.y - regular.y))
    assert shift[regular.held].max() == 0 and 0.2 * a.dx < shift.max() <= 0.25 * a.dx


def test_jittered_operator_is_symmetric_and_uses_the_general_path():
    lat, _, op, _ = build(Case(n=21, jitter=0.25, seed=3))
    A = op.A.toarray()
    assert np.abs(A - A.T).max() <= 1e-13 * np.abs(A).max()
    assert op.parts.rows.size == op.A.shape[0] - 1 or op.parts.last - op.parts.first <= 1  # no shared stencil


def test_crank_nicolson_rings_where_backward_euler_does_not():
    """At dt far above the Euler limit CN's stiff modes (amplification -> -1) ring past the
    maximum-principle band; backward Euler keeps it (its matrix inverse is non-negative)."""
    ringing = run_case(Case(integrator="crank_nicolson", dt=0.5, times=(2.0, 4.0, 8.0)))
    damped = run_case(Case(integrator="backward_euler", dt=0.5, times=(2.0, 4.0, 8.0)))
    assert ringing.attrs["dt_used"] > 10 * ringing.attrs["dt_limit_euler"]
    assert ringing.attrs["max_overshoot"] > 1.0
    assert damped.attrs["max_overshoot"] < 1e-9
