"""Grid schemes of the cellular (periodic Taylor-Green) scene: exactly divergence-free face
velocities, conservation and the Laplacian of the periodic flux form, per-face upwinding, the
orders on a translated field and the self-convergence in the cellular flow, the maximum principle
of MUSCL-MC and the 2-D time-step limits against measured spectra."""
import numpy as np
import pytest

from sphstudy.motion.advection import (advection_diffusion_rhs, faces_from_stream_function,
                                       periodic_advection_diffusion_rhs, taylor_green_faces)
from sphstudy.motion.grid_schemes import CFL, MUSCL, SSP_RK3_INTERVAL, WENO5, advective_limit, diffusive_limit
from sphstudy.stepping.runge_kutta import runge_kutta
from rk3_limits import ssp_rk3_cfl_limit, upwind5_symbol

# The cellular scene's defaults (cm, cm/s, cm^2/s).
L, U0, ALPHA, SIGMA0, C0 = 20.0, 1.0, 1e-3, 1.0, (5.0, 7.5)


def rhs(u_face, v_face, dx, alpha, scheme):
    """f(t, T, out) for runge_kutta on the flattened n x n state."""
    shape = u_face.shape
    return lambda t, T, out: periodic_advection_diffusion_rhs(
        T.reshape(shape), u_face, v_face, dx, alpha, scheme, out.reshape(shape))


def apply(T, u_face, v_face, dx, alpha, scheme):
    out = np.full_like(T, np.nan)
    periodic_advection_diffusion_rhs(T, u_face, v_face, dx, alpha, scheme, out)
    return out


def order(errors):
    """Observed orders between successive halvings of dx."""
    return np.log2(np.asarray(errors[:-1]) / np.asarray(errors[1:]))


def divergence(u_face, v_face, dx):
    """(u_{i+1/2} - u_{i-1/2} + v_{j+1/2} - v_{j-1/2}) / dx per cell."""
    return (u_face - np.roll(u_face, 1, axis=1) + v_face - np.roll(v_face, 1, axis=0)) / dx


def five_point_laplacian(T, dx):
    neighbours = np.roll(T, 1, 0) + np.roll(T, -1, 0) + np.roll(T, 1, 1) + np.roll(T, -1, 1)
    return (neighbours - 4 * T) / dx**2


@pytest.mark.parametrize("n", [32, 64])
def test_taylor_green_faces_are_face_averages_and_divergence_free(n):
    """u_face[j, i] at (x_{i+1/2}, y_j) and v_face[j, i] at (x_i, y_{j+1/2}) are the point
    velocities times sinc(k dx / 2) (the face averages of the stream function's derivative)."""
    dx, k = L / n, 2 * np.pi / L
    u_face, v_face = taylor_green_faces(n, L, U0)
    assert u_face.flags.c_contiguous and v_face.flags.c_contiguous and u_face.shape == (n, n)
    node, face = np.arange(n) * dx, (np.arange(n) + 0.5) * dx
    sinc = np.sin(k * dx / 2) / (k * dx / 2)
    u_exact = U0 * sinc * np.sin(k * face)[None, :] * np.cos(k * node)[:, None]
    v_exact = -U0 * sinc * np.cos(k * node)[None, :] * np.sin(k * face)[:, None]
    assert np.abs(u_face - u_exact).max() < 1e-13 * U0
    assert np.abs(v_face - v_exact).max() < 1e-13 * U0
    assert np.abs(divergence(u_face, v_face, dx)).max() < 1e-14
    # control: half a cell off in x (u at the nodes) the same differences are far from zero
    u_nodes = U0 * sinc * np.sin(k * node)[None, :] * np.cos(k * node)[:, None]
    assert np.abs(divergence(u_nodes, v_exact, dx)).max() > 1e-2


def test_any_stream_function_gives_divergence_free_faces():
    psi = np.random.default_rng(0).standard_normal((24, 30))
    u_face, v_face = faces_from_stream_function(psi, 0.1)
    assert np.abs(divergence(u_face, v_face, 0.1)).max() < 1e-13 * np.abs(u_face).max()


@pytest.mark.parametrize("scheme", [MUSCL, WENO5])
@pytest.mark.parametrize("alpha", [0.0, 0.3])
def test_flux_form_conserves_heat(scheme, alpha):
    n = 32
    T = np.random.default_rng(1).standard_normal((n, n))
    out = apply(T, *taylor_green_faces(n, L, U0), L / n, alpha, scheme)
    assert np.abs(out).max() > 1.0  # something moves
    assert abs(out.sum()) < 1e-14 * np.abs(out).sum()


@pytest.mark.parametrize("scheme", [MUSCL, WENO5])
def test_uniform_field_stays_uniform(scheme):
    """Exactly for constant faces (every face value is the same number); in the cellular flow up to
    the value times the round-off of the faces' divergence."""
    n, c = 32, 0.3
    dx = L / n
    T = np.full((n, n), c)
    assert np.all(apply(T, np.full((n, n), 0.7), np.full((n, n), -1.1), dx, 0.4, scheme) == 0.0)
    out = apply(T, *taylor_green_faces(n, L, U0), dx, 0.4, scheme)
    assert np.abs(out).max() < 1e-14 * c * U0 / dx


@pytest.mark.parametrize("scheme", [MUSCL, WENO5])
def test_diffusion_adds_alpha_times_the_five_point_laplacian(scheme):
    n, dx, alpha = 20, 0.05, 0.3
    T = np.random.default_rng(2).standard_normal((n, n))
    scale = alpha * np.abs(T).max() / dx**2
    still = np.zeros((n, n))
    assert np.allclose(apply(T, still, still, dx, alpha, scheme),
                       alpha * five_point_laplacian(T, dx), rtol=0, atol=1e-14 * scale)
    faces = taylor_green_faces(n, n * dx, 1.0)
    added = apply(T, *faces, dx, alpha, scheme) - apply(T, *faces, dx, 0.0, scheme)
    assert np.allclose(added, alpha * five_point_laplacian(T, dx), rtol=0, atol=1e-13 * scale)


@pytest.mark.parametrize("scheme", [MUSCL, WENO5])
def test_rows_are_the_couette_rows_and_columns_the_transposed_rows(scheme):
    """With v = 0 and u constant along each row the x part is advection_diffusion_rhs's (alpha = 0,
    rows read in isolation); transposing T and swapping u and v transposes out, bit for bit."""
    rng = np.random.default_rng(3)
    T = rng.standard_normal((12, 12))
    u_row = rng.standard_normal(12)
    couette = np.empty((14, 12))
    advection_diffusion_rhs(np.vstack([T[:1], T, T[:1]]), np.concatenate([[0.0], u_row, [0.0]]),
                            0.1, 0.0, scheme, couette)
    rows = apply(T, np.repeat(u_row[:, None], 12, axis=1), np.zeros((12, 12)), 0.1, 0.0, scheme)
    assert np.array_equal(rows, couette[1:-1])
    u_face, v_face = rng.standard_normal((2, 12, 12))
    out = apply(T, u_face, v_face, 0.1, 0.2, scheme)
    swapped = apply(T.T.copy(), v_face.T.copy(), u_face.T.copy(), 0.1, 0.2, scheme)
    assert np.array_equal(swapped, out.T)


@pytest.mark.parametrize("scheme, reach", [(MUSCL, 2), (WENO5, 3)])
def test_each_face_upwinds_on_its_own_velocity(scheme, reach):
    """out[j, i] reads T[j, i + reach] iff the face i + 1/2 flows in from the right
    (u_face[j, i] < 0) and T[j, i - reach] iff the face i - 1/2 flows in from the left; likewise in
    y. The field is a ramp, on which MUSCL's limiter keeps the central slope, so any read shows."""
    n = 16
    rng = np.random.default_rng(4)
    u_face = rng.choice([-1.0, 1.0], (n, n))
    v_face = rng.choice([-0.7, 0.7], (n, n))
    ramp = np.add.outer(2.0 * np.arange(n), np.arange(n)).astype(float)  # T[j, i] = 2 j + i
    before = apply(ramp, u_face, v_face, 0.1, 0.0, scheme)
    for j, i in [(6, 6), (7, 9), (9, 7), (8, 8)]:
        reads = [((0, reach), u_face[j, i] < 0), ((0, -reach), u_face[j, i - 1] > 0),
                 ((reach, 0), v_face[j, i] < 0), ((-reach, 0), v_face[j - 1, i] > 0)]
        for (dj, di), inflow in reads:
            T = ramp.copy()
            T[j + dj, i + di] += 1e-3
            assert (apply(T, u_face, v_face, 0.1, 0.0, scheme)[j, i] != before[j, i]) == inflow


def translated_errors(n, scheme, dt_of_dx, a=1.0, b=-0.6, t_end=0.25):
    """Errors (max, mean absolute) of sin(2 pi x) sin(2 pi y) + cos(2 pi (x - y)) / 2 on the unit
    box after advection by the constant velocity (a, b) to t_end, against the translated field."""
    dx = 1.0 / n
    x = np.arange(n) * dx
    X, Y = np.meshgrid(x, x)

    def field(X, Y):
        return np.sin(2 * np.pi * X) * np.sin(2 * np.pi * Y) + 0.5 * np.cos(2 * np.pi * (X - Y))

    steps = int(np.ceil(t_end / dt_of_dx(dx)))
    f = rhs(np.full((n, n), a), np.full((n, n), b), dx, 0.0, scheme)
    T = runge_kutta("ssp_rk3", f, field(X, Y).ravel(), 0.0, t_end / steps, [steps]).states[-1]
    error = np.abs(T - field(X - a * t_end, Y - b * t_end).ravel())
    return error.max(), error.mean()


def test_weno5_is_fifth_order_in_2d():
    """dt = 0.5 dx^(5/3): RK3's O(dt^3) stays below WENO5's O(dx^5). Measured (max norm): 4.86
    for n 20 -> 40, 4.99 for 40 -> 80. (With cos(2 pi (x + 2 y)) instead, the JS weights are still
    preasymptotic at the profile's critical points at these n: 2.5 and 2.5, as the 1-D
    advection_diffusion_rhs gives on the same columns; order 5 returns by n = 160.)"""
    errors = [translated_errors(n, WENO5, lambda dx: 0.5 * dx ** (5 / 3))[0] for n in (20, 40, 80)]
    assert np.all(order(errors) >= 4.5)


def test_muscl_mc_is_second_order_in_l1_in_2d():
    """dt = 0.25 dx. The limiter clips the extrema, where the max-norm order is lower (measured
    1.46 and 1.19; checked below 1.6, reported, not hidden); the L1 order is 1.92 and 1.97."""
    errors = np.array([translated_errors(n, MUSCL, lambda dx: 0.25 * dx) for n in (40, 80, 160)])
    assert np.all(order(errors[:, 1]) >= 1.8)
    assert np.all(order(errors[:, 0]) < 1.6)


def spot(n):
    """The scene's Gaussian spot (A = 1, Tb = 0, periodic images summed) at the nodes."""
    x = np.arange(n) * L / n
    X, Y = np.meshgrid(x, x)
    return sum(np.exp(-((X - C0[0] + a * L)**2 + (Y - C0[1] + b * L)**2) / (2 * SIGMA0**2))
               for a in (-1, 0, 1) for b in (-1, 0, 1))


def cellular_run(n, scheme, times):
    """States (len(times), n, n) of the spot in the Taylor-Green flow (U0 = 1, L = 20,
    alpha = 1e-3), dt the 2-D limit rounded down to divide times[0]; the initial heat."""
    dx = L / n
    u_face, v_face = taylor_green_faces(n, L, U0)
    dt = min(advective_limit(np.abs(u_face).max(), dx, scheme, np.abs(v_face).max()),
             diffusive_limit(ALPHA, dx))
    dt = times[0] / np.ceil(times[0] / dt)
    steps = [round(t / dt) for t in times]
    T0 = spot(n)
    states = runge_kutta("ssp_rk3", rhs(u_face, v_face, dx, ALPHA, scheme), T0.ravel(), 0.0, dt,
                         steps).states
    return states.reshape(len(times), n, n), T0.sum()


@pytest.mark.parametrize("scheme, rates", [(WENO5, (2.9, 2.6, 1.5)), (MUSCL, (1.5, 1.25, 1.1))])
def test_cellular_flow_converges(scheme, rates):
    """Max error of n = 32 and 64 against n = 128 (in percent of A; the coarse nodes are every
    2nd / 4th fine node) at 5, 10 and 20 s. Measured rates 32 -> 64: WENO5 3.2, 2.9, 1.8;
    MUSCL 1.8, 1.5, 1.4 (errors 8.5 -> 0.95 % and 24 -> 7.0 % at 5 s; the spot is only
    1.6 dx wide at n = 32 and its filaments thin at the corners, so the rates are preasymptotic:
    formally both schemes are second order in this flow, see periodic_advection_diffusion_rhs)."""
    times = (5.0, 10.0, 20.0)
    runs = {n: cellular_run(n, scheme, times) for n in (32, 64, 128)}
    fine = runs[128][0]
    errors = np.array([[100 * np.abs(runs[n][0][k] - fine[k, ::128 // n, ::128 // n]).max()
                        for n in (32, 64)] for k in range(len(times))])
    assert np.all(np.log2(errors[:, 0] / errors[:, 1]) >= rates)
    for states, heat in runs.values():  # the flux form conserves the heat through the run
        assert np.abs(states.sum(axis=(1, 2)) - heat).max() < 1e-12 * heat


def test_muscl_keeps_the_maximum_principle_at_its_cfl():
    """A square patch (values 0 and 1) in the cellular flow, alpha = 0, for 10 s at the 2-D limit
    (u_max + v_max) dt / dx = 1/2, checked after every step. Control: WENO5 at the same step
    leaves [0, 1] (measured 3.5e-3). MUSCL measured still inside at 3x the step: the limit's
    convex-combination argument is sufficient, not sharp."""
    n = 48
    dx = L / n
    u_face, v_face = taylor_green_faces(n, L, U0)
    x = np.arange(n) * dx
    X, Y = np.meshgrid(x, x)
    T0 = ((np.abs(X - 5.0) < 2.5) & (np.abs(Y - 8.0) < 2.0)).astype(float)
    dt = advective_limit(np.abs(u_face).max(), dx, MUSCL, np.abs(v_face).max())
    steps = np.arange(1, int(10.0 / dt) + 1)

    def excursion(scheme):
        result = runge_kutta("ssp_rk3", rhs(u_face, v_face, dx, 0.0, scheme), T0.ravel(), 0.0, dt,
                             steps, bounds=(0.0, 1.0))
        return result.overshoot

    assert excursion(MUSCL) <= 1e-13
    assert excursion(WENO5) > 1e-4


def advection_symbol(n, a, b):
    """Eigenvalues lambda dx of the WENO5 operator linearised about T = 0 (amplitude 1e-9: the
    smoothness indicators << eps, linear weights), constant faces (a, b), dx = 1, per Fourier mode
    (theta_x, theta_y): cos and sin inputs give the real and imaginary parts at node (0, 0)."""
    i = np.arange(n)
    a_face, b_face = np.full((n, n), a), np.full((n, n), b)
    symbol = np.empty((n, n), complex)
    for mx in range(n):
        for my in range(n):
            phase = 2 * np.pi * (mx * i[None, :] + my * i[:, None]) / n
            re = apply(1e-9 * np.cos(phase), a_face, b_face, 1.0, 0.0, WENO5)[0, 0]
            im = apply(1e-9 * np.sin(phase), a_face, b_face, 1.0, 0.0, WENO5)[0, 0]
            symbol[my, mx] = (re + 1j * im) / 1e-9
    return symbol


@pytest.mark.parametrize("a, b", [(1.0, 0.0), (0.6, -0.4), (0.3, 0.7)])
def test_weno5_2d_cfl_is_within_the_measured_linear_limit(a, b):
    """The 2-D symbol is a S(theta_x) + b S(theta_y), S the 1-D symbol of the linear fifth-order
    upwind flux (2, -13, 47, 27, -3)/60; SSP-RK3 is stable up to (|a| + |b|) nu = 1.44 (measured on
    16 x 16 for every split): CFL 0.8 on u_max + v_max keeps the 1-D margin."""
    n = 16
    symbol = advection_symbol(n, a, b)

    def s(speed):  # the 1-D symbol; a negative speed mirrors the stencil (theta -> -theta)
        return abs(speed) * upwind5_symbol(np.sign(speed) * 2 * np.pi * np.arange(n) / n)

    assert np.allclose(symbol, s(a)[None, :] + s(b)[:, None], atol=1e-6)
    assert symbol.real.max() < 1e-9
    nu = ssp_rk3_cfl_limit(symbol) * (abs(a) + abs(b))
    assert 1.3 < nu < 1.5
    assert CFL[WENO5] <= 0.6 * nu
    assert advective_limit(a, 0.1, WENO5, b) == CFL[WENO5] * 0.1 / (abs(a) + abs(b))
    assert advective_limit(a, 0.1, MUSCL) == advective_limit(a, 0.1, MUSCL, 0.0) == 0.05 / abs(a)
    assert advective_limit(0.0, 0.1, MUSCL, 0.0) == np.inf


def test_diffusive_limit_is_the_periodic_laplacians_and_sharp():
    """The periodic 5-point operator's spectrum, from its matrix, reaches -8 alpha / dx^2 (n even);
    pure diffusion of random data decays at 0.98 of diffusive_limit and grows at 1.02."""
    n, dx, alpha = 8, 0.1, 0.3
    zero = np.zeros((n, n))
    A = np.column_stack([apply(np.eye(n * n)[c].reshape(n, n), zero, zero, dx, alpha, WENO5).ravel()
                         for c in range(n * n)])
    eig = np.linalg.eigvalsh(A)
    limit = diffusive_limit(alpha, dx)
    assert eig.max() < 1e-10 * abs(eig.min())
    assert -eig.min() == pytest.approx(SSP_RK3_INTERVAL / limit, rel=1e-12)
    T0 = np.random.default_rng(5).standard_normal(n * n)
    f = rhs(zero, zero, dx, alpha, WENO5)
    for factor, grows in [(0.98, False), (1.02, True)]:
        T = runge_kutta("ssp_rk3", f, T0, 0.0, factor * limit, [400]).states[-1]
        assert (np.abs(T).max() > np.abs(T0).max()) == grows
