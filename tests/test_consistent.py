"""The consistent Laplacian: exact on quadratics at every evolving particle, first order on cubics,
second order on the plate's slowest mode with ghosts; its complex spectrum's stability limits."""
import numpy as np
import pytest

from sphstudy import Case, CaseError, run_case
from sphstudy.methods import stability
from sphstudy.stepping.integrators import INTEGRATORS
from sphstudy.sph.consistent import conditioned, fits_on_lattice
from sphstudy.sph.moment_cholesky import SMALLEST_PIVOT, scaled_cholesky
from sphstudy.sph.kernels import KERNEL_FLAGS, KERNELS
from sphstudy.motion.heat import _moment_solve, consistent_rhs
from sphstudy.motion.neighbour_lists import periodic_pairs
from sphstudy.methods.operators import assemble, assemble_full, sph_pairs
from sphstudy.sph.particles import dirichlet, wall_images, lattice, no_ghosts
from sphstudy.running.fixed_problem import build
from sphstudy.running.solver import RunFailure

KERNEL = KERNELS["cubic_spline"]
ALPHA = 2.5
# Each monomial and alpha times its Laplacian.
QUADRATICS = [(lambda x, y: 1 + 0 * x, 0.0), (lambda x, y: x, 0.0), (lambda x, y: y, 0.0),
              (lambda x, y: x * x, 2.0), (lambda x, y: x * y, 0.0), (lambda x, y: y * y, 2.0)]


def layout(n=21, h_over_dx=1.28, ghost=True, jitter=0.0, L=10.0, kernel=KERNEL):
    lat = lattice(L, L, n, jitter, 1)
    h = h_over_dx * lat.dx
    ghosts = wall_images(lat, kernel.support(h), [dirichlet(0.0)] * 4) if ghost else no_ghosts()
    return lat, ghosts, h


def laplacian_on_points(lat, ghosts, h, field, kernel=KERNEL):
    """f_q = sum_p K_qp (T_q - T_p) with T the field itself at every neighbour, ghosts included as
    points (not through the image rule): what the weights do for that neighbourhood; and the
    largest term |K_qp T_p| per particle (the round-off scale)."""
    qi, pj, K = sph_pairs(lat, ghosts, kernel, "consistent", h, ALPHA)
    px, py = np.concatenate([lat.x, ghosts.x]), np.concatenate([lat.y, ghosts.y])
    inner = lat.interior
    T_p, T_q = field(px, py)[pj], field(lat.x[inner], lat.y[inner])[qi]
    f = np.bincount(qi, weights=K * (T_q - T_p), minlength=inner.size)
    scale = np.zeros(inner.size)
    np.maximum.at(scale, qi, np.abs(K) * np.maximum(np.abs(T_p), np.abs(T_q)))
    return f, scale


@pytest.mark.parametrize("kernel", sorted(KERNELS))
@pytest.mark.parametrize("h_over_dx", [0.8, 1.0, 1.28, 2.0])
@pytest.mark.parametrize("ghost", [False, True])
@pytest.mark.parametrize("jitter", [0.0, 0.2])
def test_exact_on_every_quadratic_at_every_particle(kernel, h_over_dx, ghost, jitter):
    """Laplacians of 1, x, y, x^2, xy, y^2 are alpha (0, 0, 0, 2, 0, 2) at every interior particle,
    walls (truncated supports) included, to round-off of the largest term."""
    lat, ghosts, h = layout(h_over_dx=h_over_dx, ghost=ghost, jitter=jitter, kernel=KERNELS[kernel])
    for field, expected in QUADRATICS:
        f, scale = laplacian_on_points(lat, ghosts, h, field, KERNELS[kernel])
        assert np.abs(f - ALPHA * expected).max() <= 1e-9 * scale.max()


def test_brookshaw_is_not_exact_on_quadratics():
    """The test above can fail: Brookshaw's x^2 + y^2 gives 4 S alpha, and worse at the walls."""
    lat, ghosts, h = layout()
    qi, pj, K = sph_pairs(lat, ghosts, KERNEL, "brookshaw", h, ALPHA)
    T = lat.x**2 + lat.y**2
    px, py = np.concatenate([lat.x, ghosts.x]), np.concatenate([lat.y, ghosts.y])
    f = np.bincount(qi, weights=K * (T[lat.interior][qi] - (px**2 + py**2)[pj]))
    assert np.abs(f - 4 * ALPHA).max() > 1e-3 * ALPHA


@pytest.mark.parametrize("jitter", [0.0, 0.2])
def test_folded_rows_are_exact_on_quadratics(jitter):
    """The rows over all real columns (edge particles as columns, no ghosts): M T + c is alpha
    times the Laplacian of every quadratic T at every interior particle."""
    lat, ghosts, h = layout(ghost=False, jitter=jitter)
    M, c, _ = assemble_full(lat, ghosts, KERNEL, "consistent", h, ALPHA)
    for field, expected in QUADRATICS:
        T = field(lat.x, lat.y)
        assert np.abs(M @ T + c - ALPHA * expected).max() <= 1e-9 * abs(M).max() * np.abs(T).max()


@pytest.mark.parametrize("jitter", [0.0, 0.2])
def test_ghosts_fold_by_their_image_rule(jitter):
    """With ghosts, M T + c equals the weights applied to the real values and the images'
    T_g = 2 Tb - T_s (one wall) or T_s (corner), Tb = 3."""
    lat, _, h = layout(jitter=jitter)
    ghosts = wall_images(lat, KERNEL.support(h), [dirichlet(3.0)] * 4)
    M, c, _ = assemble_full(lat, ghosts, KERNEL, "consistent", h, ALPHA)
    T = np.random.default_rng(4).uniform(0, 100, lat.x.size)
    images = np.where(ghosts.sign < 0, 6.0 - T[ghosts.source], T[ghosts.source])
    qi, pj, K = sph_pairs(lat, ghosts, KERNEL, "consistent", h, ALPHA)
    direct = np.bincount(qi, weights=K * (T[lat.interior][qi] - np.concatenate([T, images])[pj]))
    assert np.abs(M @ T + c - direct).max() <= 1e-12 * np.abs(direct).max()


def cubic_error(lat, ghosts, h):
    """Largest |consistent Laplacian - exact| of x^3 + x y^2 + y^3 over the interior particles."""
    field = lambda x, y: x**3 + x * y * y + y**3  # noqa: E731
    f, _ = laplacian_on_points(lat, ghosts, h, field)
    x, y = lat.x[lat.interior], lat.y[lat.interior]
    return np.abs(f - ALPHA * (6 * x + 2 * x + 6 * y)).max()


@pytest.mark.parametrize("ghost, jitter", [(False, 0.0), (False, 0.2), (True, 0.2)])
def test_cubic_error_is_first_order_and_nonzero(ghost, jitter):
    """On cubics the error is O(h): scaling the whole layout (plate, dx, h, jitter) by 1/2 halves
    it exactly (the third derivatives are constant), and it is not zero (not exact beyond order 2)."""
    coarse = cubic_error(*layout(ghost=ghost, jitter=jitter, L=10.0))
    fine = cubic_error(*layout(ghost=ghost, jitter=jitter, L=5.0))
    assert coarse == pytest.approx(2 * fine, rel=1e-6)
    assert coarse > 1e-2 * ALPHA * 6 * 0.5  # of the third derivatives times dx = 0.5 cm


@pytest.mark.parametrize("ghost", [False, True])
def test_symmetric_neighbourhoods_are_exact_on_cubics(ghost):
    """A lattice neighbourhood that is point-symmetric (every one with ghost points, those farther
    than the support from the walls without) cancels odd terms: cubics are exact there, so the
    jittered and one-sided wall rows are what make the cubic error above."""
    lat, ghosts, h = layout(n=41, ghost=ghost)
    field = lambda x, y: x**3 + x * y * y + y**3  # noqa: E731
    f, scale = laplacian_on_points(lat, ghosts, h, field)
    x, y = lat.x[lat.interior], lat.y[lat.interior]
    far = np.minimum(np.minimum(x, 10 - x), np.minimum(y, 10 - y)) >= 2 * h
    symmetric = np.ones_like(far) if ghost else far
    assert np.abs(f - ALPHA * (8 * x + 6 * y))[symmetric].max() <= 1e-9 * scale.max()
    assert far.sum() > 0.5 * far.size


@pytest.mark.parametrize("ghost", [False, True])
def test_slowest_mode_converges_at_second_order(ghost):
    """On the plate's slowest mode sin(pi x/L) sin(pi y/L) (zero on the walls, odd across them, so
    its ghost images are exact) the folded operator's error falls by 4 per halving of dx with ghosts;
    without them the one-sided wall rows are first order, their error halving."""
    L, errors = 10.0, []
    for n in (41, 81, 161):
        lat, ghosts, h = layout(n=n, ghost=ghost, L=L)
        op = assemble(lat, ghosts, KERNEL, "consistent", h, ALPHA, 0.0)
        mode = np.sin(np.pi * lat.x / L) * np.sin(np.pi * lat.y / L)
        exact = -ALPHA * 2 * (np.pi / L) ** 2 * mode[lat.interior]
        errors.append(np.abs(op.A @ mode[lat.interior] + op.b - exact).max())
    orders = np.log2(np.array(errors[:-1]) / errors[1:])
    assert orders == pytest.approx(2.0 if ghost else 1.0, abs=0.1)


def test_too_few_neighbours_is_refused():
    """h/dx = 0.6 reaches only the four nearest lattice sites: no xy term, no quadratic fit."""
    with pytest.raises(CaseError, match="h_over_dx"):
        build(Case(n=11, h_over_dx=0.6, laplacian="consistent"))


EXPLICIT = [name for name, record in INTEGRATORS.items() if not record.implicit]


@pytest.mark.parametrize("name", EXPLICIT)
def test_ray_limit_on_the_real_axis_is_the_symmetric_limit(name):
    """On the negative real axis the region's exit is the real interval c / |lambda|."""
    from sphstudy.stepping.nonsymmetric import dt_limit

    assert dt_limit(name, np.array([-50.0 + 0j, -3.0])) == pytest.approx(
        stability.dt_limit(name, 50.0), rel=1e-12)


def test_euler_ray_limit_is_the_disc_chord():
    """|1 + dt lambda| <= 1 exactly for dt <= 2 |Re lambda| / |lambda|^2."""
    from sphstudy.stepping.nonsymmetric import ray_limits

    lam = np.array([-3.0 + 4.0j, -1.0 - 0.1j, -7.0 + 7.0j])
    np.testing.assert_allclose(ray_limits("euler", lam), -2 * lam.real / np.abs(lam) ** 2, rtol=1e-10)
    assert ray_limits("euler", np.array([0.5 + 1.0j]))[0] == 0  # growing from the start


def rotation_operator(a, b):
    """du/dt = [[a, -b], [b, a]] u: eigenvalues a +- i b, a non-symmetric 2 x 2 operator."""
    from sphstudy.sph import spmv
    from sphstudy.methods.operators import Operator
    import scipy.sparse as sp

    A = sp.csr_matrix(np.array([[a, -b], [b, a]]))
    return Operator(A=A, b=np.zeros(2), neighbours=np.zeros(2, int), parts=spmv.plan(A))


@pytest.mark.parametrize("name", EXPLICIT)
@pytest.mark.parametrize("b", [3.0, 20.0])
def test_complex_limit_separates_bounded_from_growing(name, b):
    """The integrators realise the stated regions off the real axis: eigenvalues -10 +- i b are
    bounded at 0.99 of the ray limit and grow at 1.01 of it."""
    from sphstudy.stepping.integrators import integrate
    from sphstudy.stepping.nonsymmetric import dt_limit

    limit = dt_limit(name, np.array([-10.0 + b * 1j]))
    for fraction, grows in ((0.99, False), (1.01, True)):
        u = integrate(name, rotation_operator(-10.0, b), np.ones(2), fraction * limit, [20000]).states[-1]
        assert (not np.abs(u).max() <= 1e3) == grows, (fraction, u)


@pytest.mark.parametrize("n, dense_below", [(21, 300), pytest.param(31, None, marks=pytest.mark.slow)],
                         ids=["361-unknowns", "841-unknowns"])
def test_arnoldi_limits_match_the_dense_spectrum(monkeypatch, n, dense_below):
    """Above the dense size (nonsymmetric._DENSE_BELOW: 841 unknowns at n = 31; quick: 361 at
    n = 21 over a dense size lowered to 300) the Ritz values of largest modulus give the same
    limits as every eigenvalue, to 1e-7, on a jittered plate without ghosts (complex spectrum)."""
    import scipy.linalg
    from sphstudy.stepping import nonsymmetric

    if dense_below is not None:
        monkeypatch.setattr(nonsymmetric, "_DENSE_BELOW", dense_below)
    case = Case(n=n, h_over_dx=2.0, ghost=False, jitter=0.2, seed=1, laplacian="consistent")
    lat, _, op, _ = build(case)
    assert op.A.shape[0] >= nonsymmetric._DENSE_BELOW  # the Arnoldi path
    dense = scipy.linalg.eigvals(op.A.toarray())
    assert np.abs(dense.imag).max() > 1e-3 * np.abs(dense).max()  # complex indeed
    limits = stability.analyse(op, lat, case)
    for name in EXPLICIT:
        assert limits[f"dt_limit_{name}"] == pytest.approx(nonsymmetric.dt_limit(name, dense), rel=1e-7)
    assert limits["lambda_slowest"] == pytest.approx(dense.real.max(), rel=1e-9)


STRESSED = dict(n=21, h_over_dx=2.0, jitter=0.2, seed=1, laplacian="consistent", dt="auto",
                times=(8.0,))  # negative weights, complex spectrum


@pytest.mark.parametrize("name", EXPLICIT)
def test_stable_run_near_the_limit_completes(name):
    """At 0.9 of its limit a run overshoots the band (negative weights) yet is not stopped, and
    stays accurate."""
    ds = run_case(Case(integrator=name, dt_fraction=0.9, **STRESSED))
    assert ds.attrs["status"] == "completed" and ds.attrs["dt_used"] > 0.85 * ds.attrs["dt_limit"]
    assert ds.max_abs_error.values[-1] < 2.0


@pytest.mark.parametrize("name", EXPLICIT)
def test_run_beyond_the_limit_is_stopped(name):
    with pytest.raises(RunFailure) as caught:
        run_case(Case(integrator=name, dt_fraction=1.1, allow_unstable=True, **STRESSED))
    attrs = caught.value.record.attrs
    assert attrs["status"] == "unstable" and attrs["dt_used"] > attrs["dt_limit"]


def test_operator_is_not_symmetric_and_implicit_steps_solve_it():
    """Backward Euler's step solves (I - dt A) u1 = u0 + dt b through the general SuperLU path."""
    from sphstudy.stepping.integrators import integrate
    from sphstudy.methods.operators import is_symmetric

    _, _, op, _ = build(Case(n=21, jitter=0.2, seed=1, laplacian="consistent"))
    assert not is_symmetric(op.A)
    u0, dt = np.full(op.A.shape[0], 100.0), 0.5
    u1 = integrate("backward_euler", op, u0, dt, [1]).states[0]
    residual = u1 - dt * (op.A @ u1) - u0 - dt * op.b
    assert np.abs(residual).max() <= 1e-10 * 100.0


def moment_matrix_with_last_pivot(pivot):
    """A 5 x 5 moment-like matrix D C D (D = powers of 2, so its Jacobi scaling is exactly C) whose
    Cholesky factorisation ends with the squared pivot ``pivot`` times its largest diagonal entry:
    C = I but for C_34 = C_43 = sqrt(1 - pivot). Its eigenvalue ratio is far below ``pivot``."""
    C = np.eye(5)
    C[3, 4] = C[4, 3] = np.sqrt(1.0 - pivot)
    D = np.diag(2.0 ** np.arange(-2, 3))
    return D @ C @ D


@pytest.mark.parametrize("side", [1.0 - 1e-3, 1.0 + 1e-3])
def test_the_fixed_moving_and_planning_paths_call_a_moment_matrix_singular_alike(side):
    # One criterion: before, the fixed operator tested the eigenvalue ratio (1e-10) and the moving
    # particles' solve the Jacobi-scaled pivot (1e-10), so a matrix between the two got two verdicts.
    M = moment_matrix_with_last_pivot(side * SMALLEST_PIVOT)
    fixed = bool(conditioned(M[None])[0])
    upper = M[np.triu_indices(5)][None]
    beta = np.full((1, 5), np.nan)
    moving = _moment_solve(upper, 0, np.empty((5, 5)), np.empty(5), np.empty(5), beta)
    planning = scaled_cholesky(np.tril(M), np.empty(5))  # uncompiled, as a case's check runs it
    assert fixed == moving == planning == (side > 1.0)
    if moving:  # and solves M beta = (0, 0, 1, 0, 1) (to the accuracy its condition allows)
        np.testing.assert_allclose(beta[0], np.linalg.solve(M, [0, 0, 1, 0, 1]), rtol=1e-3)


@pytest.mark.parametrize("kernel", sorted(KERNELS))
def test_the_moving_path_refuses_the_lattice_the_planning_refuses(kernel):
    # Just inside the support the diagonal neighbours' weight is ~0: the moving particles' solve
    # (scaled to a unit diagonal) passed such a matrix, which the fixed operator refuses.
    n = 12
    x, y = (v.ravel().astype(float) for v in np.meshgrid(np.arange(n), np.arange(n)))
    flag = KERNEL_FLAGS[kernel]
    reach = np.sqrt(2.0) / KERNELS[kernel].support_factor
    for h, fits in ((reach * (1 + 1e-9), False), (reach * 1.01, True)):
        pi, pj = periodic_pairs(x, y, float(n), KERNELS[kernel].support(h), Ly=float(n))
        out = np.empty(n * n)
        bad = consistent_rhs(x, y, np.ones(n * n), pi, pj, flag, h, 1.0, 1.0, float(n), np.arange(n * n),
                             out, float(n))
        assert fits_on_lattice(KERNELS[kernel], h) == fits and bad == (0 if fits else n * n)
