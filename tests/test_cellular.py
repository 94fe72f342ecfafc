"""The cellular scene (sphstudy.scenes.cellular) end to end: its declared defaults, the lattice
operator's stability limit against a dense eigensolver, the particles' integrated positions
against scipy's ODE solver, SPH against the exact diffusing spot where the flow is off, the
failure record of the consistent Laplacian on disordered particles, the reference recorded in
each case file, and dt = accurate's time error checked by an independent finer run."""
import math

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

from sphstudy.motion.heat import RHS
from sphstudy.motion.neighbour_lists import periodic_pairs
from sphstudy.sph.kernels import KERNEL_FLAGS
from sphstudy.running import carried_particles, moving_solver
from sphstudy.cases.case import Case
from sphstudy.cli import main
from sphstudy.running.outcome import RunFailure
from sphstudy.running.solver import solve
from sphstudy.common.parameters import CaseError
from sphstudy.scenes import SCENES

CELLULAR = SCENES["cellular"]


def small(**changes):
    """A cheap cellular case: n = 16 on a box of 8 cm, a spot of 1 cm, to 1 s."""
    given = {"scene": "cellular", "n": 16, "L": 8.0, "c0x": 2.0, "c0y": 3.0, "t_end": 1.0, "times": (0.5, 1.0),
             "alpha": 0.01}
    return Case(**{**given, **changes})


def test_the_scene_declares_its_reference_case():
    case = Case(scene="cellular")
    assert (case.L, case.U0, case.sigma0, case.c0x, case.c0y) == (20.0, 1.0, 1.0, 5.0, 7.5)
    assert CELLULAR.peclet(case) == pytest.approx(1000.0)
    assert case.t_end == 20.0 and case.times == (5.0, 10.0, 20.0)
    assert case.dx == 20.0 / case.n and case.ghost is False
    # A name lists what differs from the declared defaults (not the scene's), so that a scene's
    # defaults can change without renaming a file: the scene's own reference case names them.
    assert case.name() == (f"cellular_n{case.n}_h{case.h_over_dx:g}_ghost0_integrator-rk4_dt-auto_t_end20_"
                           "times5-10-20_L20_alpha0.001_c0x5_c0y7.5")
    # A default follows the method: the grid schemes step with SSP-RK3, whose CFL limit they carry.
    assert Case(scene="cellular", method="fd").integrator == "ssp_rk3"
    # The plates keep theirs.
    assert Case().L == 10.0 and Case().times == (1.0, 4.0, 8.0)


def test_an_explicit_value_the_scene_cannot_use_stays_an_error():
    with pytest.raises(CaseError, match="ghost"):
        Case(scene="cellular", ghost=True)
    with pytest.raises(CaseError, match="integrator"):
        Case(scene="cellular", method="fd", integrator="rk4")
    with pytest.raises(CaseError, match="method"):
        Case(method="spectral")  # a periodic box only
    with pytest.raises(CaseError, match="sigma0"):
        Case(scene="cellular", n=16, sigma0=1.0)  # dx = 1.25 cm: the spot is not resolved
    with pytest.raises(CaseError, match="remesh_every"):
        Case(scene="couette", alpha=0.001, t_end=2.0, remesh_every=2)  # rigid rows never disorder


def test_the_command_line_takes_the_scenes_defaults(tmp_path, capsys):
    """Options not given are not passed, so the scene's defaults apply; a given one is checked."""
    assert main(["run", "--scene", "cellular", "--n", "16", "--L", "8", "--c0x", "2", "--c0y", "3",
                 "--t-end", "0.5", "--alpha", "0.01", "-q", "-o", str(tmp_path / "c.nc")]) == 0
    assert main(["run", "--scene", "cellular", "--ghost", "-q", "-o", str(tmp_path / "d.nc")]) == 2
    assert "--ghost" in capsys.readouterr().err


@pytest.mark.parametrize("laplacian", ["brookshaw", "consistent"])
def test_the_lattice_limit_is_the_dense_operators(laplacian):
    """lattice_limit from the stencil's symbol against every eigenvalue of the operator assembled
    column by column from the one right-hand side, on a periodic 12 x 12 lattice."""
    n, h_over_dx = 12, 1.25
    x, y = (v.ravel().astype(float) for v in np.meshgrid(np.arange(n), np.arange(n)))
    pi, pj = periodic_pairs(x, y, float(n), 2.0 * h_over_dx, Ly=float(n))
    everyone = np.arange(n * n)
    A = np.empty((n * n, n * n))
    for column in range(n * n):
        unit = np.zeros(n * n)
        unit[column] = 1.0
        RHS[laplacian](x, y, unit, pi, pj, KERNEL_FLAGS["cubic_spline"], h_over_dx, 1.0,
                       1.0, float(n), everyone, A[:, column], float(n))
    eigenvalues = scipy.linalg.eigvals(A)
    from sphstudy.stepping import nonsymmetric

    dense = nonsymmetric.dt_limit("rk4", eigenvalues[np.abs(eigenvalues) > 1e-9])
    assert carried_particles.lattice_limit("rk4", "cubic_spline", laplacian, h_over_dx, n) == pytest.approx(dense, rel=1e-6)


def test_the_particles_follow_the_flow():
    """RK4 positions of the SPH run against scipy's adaptive solver of dx/dt = u(x)."""
    case = small(U0=1.0, alpha=0.01, t_end=2.0, times=(1.0, 2.0), dt=0.05)
    problem = carried_particles.FlowParticles(case, CELLULAR)
    result = problem.integrate("rk4", 0.05, np.array([20, 40]), (-np.inf, np.inf), np.inf, lambda s: None)
    x0, y0 = problem.x0, problem.y0

    def flow(t, z):
        u, v = CELLULAR.velocity(case, z[:x0.size], z[x0.size:])
        return np.concatenate([u, v])

    exact = scipy.integrate.solve_ivp(flow, (0.0, 2.0), np.concatenate([x0, y0]), rtol=1e-11, atol=1e-12,
                                      t_eval=[1.0, 2.0]).y
    n = x0.size
    for k in range(2):
        x, y = result.states[k][n:2 * n], result.states[k][2 * n:]
        assert np.abs(x - exact[:n, k]).max() < 1e-6 and np.abs(y - exact[n:, k]).max() < 1e-6


def test_sph_converges_to_the_diffusing_spot_without_flow():
    """U0 = 0: the reference is the exact diffusing periodic Gaussian; Brookshaw's error falls
    with n (its lattice error is second order at a fixed h/dx)."""
    errors = []
    for n in (32, 64):
        case = Case(scene="cellular", n=n, L=8.0, c0x=4.0, c0y=4.0, U0=0.0, alpha=0.05, t_end=1.0,
                    times=(1.0,), h_over_dx=1.25)
        data = solve(case)
        x, y = data.coords["x_position"][1][0], data.coords["y_position"][1][0]
        sigma2 = case.sigma0**2 + 2.0 * case.alpha * case.t_end
        exact = case.Tb + (case.Ti - case.Tb) * case.sigma0**2 / sigma2 * CELLULAR.spot(case, x, y, sigma2)
        assert np.abs(data.data_vars["T_exact"][1][0] - exact).max() < 1e-9 * case.Ti  # the reference
        errors.append(data.data_vars["max_abs_error"][1][0])
    assert 3.0 < errors[0] / errors[1] < 5.0  # second order


def test_every_stored_field_is_computed():
    """The fields hold a value at every site (each particle at the site it started from), the
    positions where the particles are, the disorder measures at every output time."""
    data = solve(small(U0=1.0))
    for name in ("T", "T_exact", "error"):
        assert np.isfinite(data.data_vars[name][1]).all()
    x = data.coords["x_position"][1]
    assert np.isfinite(x).all() and (x >= 0).all() and (x < 8.0).all()
    assert data.data_vars["spacing_ratio"][1][-1] > 1.0  # the flow disordered them
    assert data.attrs["reference"].startswith("cellular_n") and data.attrs["reference_space_error"].size == 2


def test_the_consistent_laplacian_on_disordered_particles_fails_with_a_record():
    """Its moment matrices turn singular as the corners stretch the particles: a failure record
    with its time, not NaNs called completed."""
    case = Case(scene="cellular", n=32, L=10.0, c0x=2.5, c0y=3.75, sigma0=0.5, laplacian="consistent",
                alpha=0.001, t_end=10.0, times=(10.0,))
    with pytest.raises(RunFailure) as failure:
        solve(case)
    record = failure.value.record.attrs
    assert record["status"] == "unstable" and 0.0 < record["failed_time"] < 10.0
    assert "singular" in record["reason"]


def test_dt_accurate_keeps_the_time_error_below_a_hundredth_of_the_space_error():
    """The chosen step's time error, measured against a run at a quarter of it (not the search's
    own doubling), is below TIME_ERROR_FRACTION of its space error, and the step is the largest
    of the halvings that is."""
    case = Case(scene="couette", n=41, alpha=0.001, t_end=2.0, times=(1.0, 2.0), integrator="rk4",
                h_over_dx=1.25, dt="accurate")
    data = solve(case)
    dt = data.attrs["dt_used"]
    fine = solve(case.replace(dt=dt / 4))
    amplitude = case.Ti - case.Tb
    time_error = np.nanmax(np.abs(data.data_vars["T"][1] - fine.data_vars["T"][1]), axis=(1, 2)) / amplitude
    space_error = data.data_vars["max_abs_error"][1] / 100.0
    assert np.all(time_error <= moving_solver.TIME_ERROR_FRACTION * space_error * 1.1)
    if dt < case.output_step_unit:  # twice the step fails the criterion (the search did not stop early)
        coarse = solve(case.replace(dt=2 * dt))
        coarse_error = np.nanmax(np.abs(coarse.data_vars["T"][1] - fine.data_vars["T"][1]), axis=(1, 2)) / amplitude
        assert np.any(coarse_error > 0.5 * moving_solver.TIME_ERROR_FRACTION * space_error)


def test_a_moving_run_above_its_limit_is_held_to_the_tight_band():
    """allow_unstable on a scheme that may overshoot within its limit: above the limit the tight
    band holds (as on the fixed scenes), so the blow-up is stopped, not recorded as completed."""
    case = Case(scene="couette", n=41, t_end=1.0, times=(0.5, 1.0), integrator="rk4", c0y=0.0, dt=0.5,
                alpha=1.0, h_over_dx=1.28, allow_unstable=True, laplacian="consistent")
    with pytest.raises(RunFailure) as failure:
        solve(case)
    assert failure.value.record.attrs["status"] == "unstable"


def test_moving_errors_are_in_percent_of_the_amplitude():
    """The problem is linear in Ti - Tb: a spot of amplitude 1 over 99 degC has the errors, in
    percent of Ti - Tb, of the same spot over 0 degC (not a hundredth of them, as in percent of Ti)."""
    base = {"scene": "couette", "n": 21, "alpha": 0.001, "t_end": 1.0, "integrator": "rk4", "dt": 0.05}
    over = solve(Case(**base, Ti=100.0, Tb=99.0)).data_vars["max_abs_error"][1]
    plain = solve(Case(**base, Ti=1.0, Tb=0.0)).data_vars["max_abs_error"][1]
    assert over == pytest.approx(plain, rel=1e-8)


def test_the_channels_fields_hold_computed_values_or_nan():
    """At a strain where rows do not land on columns (two particles of a row nearest one column),
    the stored fields hold computed values or NaN, never uninitialised memory."""
    case = Case(scene="couette", n=31, alpha=0.001, t_end=0.5, times=(0.5,), dt="auto", integrator="rk4")
    data = solve(case)
    exact, x = data.data_vars["T_exact"][1], data.coords["x_position"][1]
    set_ = ~np.isnan(exact)
    assert np.array_equal(set_, ~np.isnan(x)) and (~set_).any()  # some columns hold no particle
    assert (x[set_] >= 0).all() and (x[set_] < case.Lx).all()
    assert (exact[set_] >= case.Tb - 1e-9).all() and (exact[set_] <= case.Ti + 1e-9).all()
