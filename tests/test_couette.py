"""The moving scene end to end (scenes/couette.py, running/moving_particles.py): its checks, the moving
right-hand side against the frozen operator the stability analysis uses, the grid schemes'
agreement where nothing moves, the convergence of each method, and the files it writes."""
import numpy as np
import pytest

from sphstudy import Case, CaseError
from sphstudy.running import moving_particles
from sphstudy.cases.names import case_from_name
from sphstudy.common.progress import Progress
from sphstudy.scenes import SCENES
from sphstudy.running.solver import RunFailure, solve

SCENE = SCENES["couette"]
# A small, fast channel: the defaults' Gaussian at Pe = 100, to strain 1.
FAST = dict(scene="couette", alpha=0.01, t_end=1.0, times=[0.5, 1.0], dt="auto")


def couette(**changes):
    return Case(**{**FAST, **changes})


def final_error(case):
    return float(solve(case).data_vars["max_abs_error"][1][-1])


@pytest.mark.parametrize("changes, parameter", [
    ({"c0y": 9.0}, "c0y"),  # the Gaussian at the plate: the unbounded exact solution no longer holds
    ({"Lx": 20.3}, "Lx"),  # not a whole number of dx
    ({"integrator": "leapfrog"}, "integrator"),  # no Butcher tableau: no stage at its own time
    ({"method": "fd", "ghost": False, "advection": "weno5", "integrator": "rk4"}, "integrator"),
    ({"jitter": 0.1}, "jitter"),
])
def test_the_moving_scene_refuses_what_it_cannot_do(changes, parameter):
    with pytest.raises(CaseError, match=rf"^{parameter} = "):
        couette(**changes)


def test_a_fixed_scene_takes_no_advection_scheme():
    with pytest.raises(CaseError, match="^advection = 'weno5': only used with method: fd on a moving scene"):
        Case(method="fd", ghost=False, advection="weno5")


@pytest.mark.parametrize("laplacian", ["brookshaw", "consistent"])
@pytest.mark.parametrize("t", [0.0, 0.37, 1.5])
def test_the_moving_right_hand_side_is_the_frozen_operator_at_its_time(laplacian, t):
    """The stability analysis' operator (fold and restrict, numpy weights) and the stepping's numba
    right-hand side at the positions of time t are one operator: f(t, u) = A(t) u + b(t)."""
    case = couette(n=21, laplacian=laplacian, integrator="rk4")
    problem = moving_particles.Lagrangian(case, SCENE)
    op = moving_particles.operator(problem.particles, t, laplacian, case.kernel, case.h, case.alpha)
    u = np.random.default_rng(3).uniform(-1.0, 1.0, problem.u0.size)
    out = np.empty_like(u)
    problem.f(t, u, out)
    np.testing.assert_allclose(out, op.A @ u + op.b, rtol=0, atol=1e-10 * np.abs(out).max())


@pytest.mark.parametrize("laplacian", ["brookshaw", "consistent"])
def test_the_patch_gives_the_channels_stability_limit(laplacian):
    """The frozen operator's limit is taken on a small periodic patch of unit spacing and diffusivity
    (dense eigenvalues), scaled by dx^2 / alpha: within 1 % of the whole channel's own (Lanczos or
    Arnoldi on the case's operator), at a sheared strain."""
    from sphstudy.stepping import nonsymmetric
    from sphstudy.methods import stability

    case = couette(n=41, laplacian=laplacian, integrator="rk4")
    problem = moving_particles.Lagrangian(case, SCENE)
    t = 0.3 / case.gamma
    op = moving_particles.operator(problem.particles, t, laplacian, case.kernel, case.h, case.alpha)
    inner = problem.particles.evolving
    x, y = problem.particles.motion.positions(t)
    start = stability.plane_wave_guess(op.A, x[inner], y[inner], case.dx, SCENE.envelope(case, x[inner], y[inner]))
    if op.symmetric:
        whole = stability.dt_limit("rk4", abs(stability.lanczos_extreme(op.A, start, "lowest")))
    else:
        whole = nonsymmetric.dt_limit("rk4", nonsymmetric.arnoldi_fastest(op.A, start))
    support = 2.0 * case.h_over_dx
    patch = SCENE.patch(moving_particles.PATCH_ROWS, moving_particles.PATCH_COLUMNS, support)
    patched = moving_particles.explicit_limit("rk4", moving_particles.operator(
        patch, 0.3, laplacian, case.kernel, case.h_over_dx, 1.0))
    assert patched * case.dx**2 / case.alpha == pytest.approx(whole, rel=0.01)


def test_without_flow_the_three_grid_schemes_are_one_diffusion():
    """gamma = 0: no advection, and the co-moving grid is the Eulerian one; all three give the
    five-point diffusion's answer (to round-off: their sums run in other orders)."""
    T = [solve(couette(n=21, gamma=0.0, method="fd", ghost=False, advection=scheme, integrator="ssp_rk3",
                       dt=0.05)).data_vars["T"][1] for scheme in ("muscl", "weno5", "comoving")]
    np.testing.assert_allclose(T[1], T[0], rtol=0, atol=1e-12 * 100)
    np.testing.assert_allclose(T[2], T[0], rtol=0, atol=1e-12 * 100)


def test_sph_particles_are_back_on_the_lattice_at_integer_strain():
    """Positions are exact: at strain 1 every row has moved by whole spacings (n odd)."""
    data = solve(couette(n=21, integrator="rk4"))
    x = data.coords["x_position"][1][-1]
    spacing = SCENE.spacing(couette(n=21))
    np.testing.assert_allclose(x / spacing, np.round(x / spacing), atol=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("changes, low", [
    ({"laplacian": "consistent", "integrator": "rk4"}, 1.7),
    ({"method": "fd", "ghost": False, "advection": "comoving", "integrator": "ssp_rk3"}, 1.7),
    ({"method": "fd", "ghost": False, "advection": "weno5", "integrator": "ssp_rk3"}, 1.7),
])
def test_each_method_converges(changes, low):
    """Halving dx cuts the error by at least 2^low (second order: the consistent Laplacian, the
    co-moving grid's central differences; WENO5's advection is fifth order, its diffusion second)."""
    coarse, fine = (final_error(couette(n=n, **changes)) for n in (41, 81))
    assert np.log2(coarse / fine) > low, (coarse, fine)


def test_a_step_above_the_frozen_limit_is_refused_and_auto_stays_below_it():
    case = couette(n=41, alpha=0.1, c0y=0.0, integrator="euler", t_end=2.0, times=[2.0])
    data = solve(case)
    limit = data.attrs["dt_limit"]
    assert data.attrs["dt_used"] <= case.dt_fraction * limit and limit < 2.0
    with pytest.raises(RunFailure, match="exceeds"):
        solve(case.replace(dt=2.0))


def test_a_case_file_names_its_case_and_carries_the_peclet_number(tmp_path):
    from sphstudy.files.netcdf import read_case, write_case

    case = couette(n=21, integrator="rk4")
    path = tmp_path / f"{case.name()}.nc"
    write_case(solve(case, Progress()), path)
    data = read_case(path)
    assert case_from_name(path.stem) == case
    assert data.attrs["peclet"] == pytest.approx(case.gamma * case.sigma0**2 / case.alpha)
    assert data.attrs["status"] == "completed"
