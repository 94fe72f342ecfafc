"""Grid schemes for heat carried by plane Couette flow: orders against exact solutions, the
conservation and upwinding the flux form promises, TVD of MUSCL-MC, the co-moving operator's sign,
and the time-step limits against measured spectra."""
import numpy as np
import pytest

from sphstudy.motion.advection import advection_diffusion_rhs, comoving_rhs
from sphstudy.motion.grid_schemes import (CFL, MUSCL, SCHEMES, SSP_RK3_INTERVAL, WENO5, advective_limit,
                                          diffusive_limit)
from rk3_limits import ssp_rk3_cfl_limit, upwind5_symbol


def rk3(T, rhs, dt, steps, each=None):
    """SSP-RK3 (Shu & Osher 1988): ``steps`` steps of dt for T' = rhs(T, t) (rhs(T, t, out) fills
    out). ``each(T)`` is called after every step. Returns the final state."""
    out = np.empty_like(T)
    t = 0.0
    for _ in range(steps):
        rhs(T, t, out)
        T1 = T + dt * out
        rhs(T1, t + dt, out)
        T2 = 0.75 * T + 0.25 * (T1 + dt * out)
        rhs(T2, t + 0.5 * dt, out)
        T = T / 3.0 + (2.0 / 3.0) * (T2 + dt * out)
        t += dt
        if each is not None:
            each(T)
    return T


def eulerian(u, dx, alpha, scheme):
    return lambda T, t, out: advection_diffusion_rhs(T, u, dx, alpha, scheme, out)


def order(errors):
    """Observed orders between successive halvings of dx."""
    return np.log2(np.asarray(errors[:-1]) / np.asarray(errors[1:]))


# Three advected rows of different speed and both signs between the (unused) wall rows.
ROW_SPEEDS = np.array([0.0, 1.0, -0.7, 0.4, 0.0])


def advect_sine(nx, scheme, dt_of_dx, t_end=1.0):
    """Errors (max, mean absolute) of sin(2 pi x / Lx) advected to t_end on rows of ROW_SPEEDS, Lx = 1."""
    dx = 1.0 / nx
    x = np.arange(nx) * dx
    T = np.zeros((ROW_SPEEDS.size, nx))
    T[1:-1] = np.sin(2 * np.pi * x)
    steps = int(np.ceil(t_end / dt_of_dx(dx)))
    T = rk3(T, eulerian(ROW_SPEEDS, dx, 0.0, scheme), t_end / steps, steps)
    error = T[1:-1] - np.sin(2 * np.pi * (x[None, :] - ROW_SPEEDS[1:-1, None] * t_end))
    return np.abs(error).max(), np.abs(error).mean()


def test_scheme_names():
    assert SCHEMES == {"muscl": MUSCL, "weno5": WENO5} and MUSCL != WENO5


def test_weno5_is_fifth_order_in_the_max_norm():
    """dt = 0.5 dx^(5/3): RK3's O(dt^3) error scales as dx^5 and stays below WENO5's. Measured
    (max norm): 4.84 for nx 20 -> 40, 5.01 for 40 -> 80, 5.01 for 80 -> 160."""
    errors = [advect_sine(nx, WENO5, lambda dx: 0.5 * dx ** (5 / 3))[0] for nx in (40, 80)]
    assert order(errors)[0] >= 4.5


def test_muscl_mc_is_second_order_in_l1():
    """dt = 0.4 dx (RK3's O(dx^3) is below MUSCL's O(dx^2)). The limiter clips the extrema: there
    the max-norm order is only about 1.2 (checked below 1.6, so that this is reported honestly)."""
    errors = np.array([advect_sine(nx, MUSCL, lambda dx: 0.4 * dx) for nx in (80, 160)])
    assert order(errors[:, 1])[0] >= 1.8
    assert order(errors[:, 0])[0] < 1.6


@pytest.mark.parametrize("scheme", [MUSCL, WENO5])
def test_diffusion_is_second_order(scheme):
    """u = 0: sin(pi y / H) sin(2 pi x / Lx) decays as exp(-alpha (pi^2/H^2 + 4 pi^2/Lx^2) t)."""
    H, Lx, alpha, t_end = 1.0, 2.0, 0.5, 0.05
    errors = []
    for n in (17, 33):
        dx = H / (n - 1)
        nx = round(Lx / dx)
        y, x = np.arange(n) * dx, np.arange(nx) * dx
        shape = np.sin(np.pi * y / H)[:, None] * np.sin(2 * np.pi * x / Lx)[None, :]
        steps = int(np.ceil(t_end / (0.5 * diffusive_limit(alpha, dx, 0.0))))
        T = rk3(shape.copy(), eulerian(np.zeros(n), dx, alpha, scheme), t_end / steps, steps)
        decay = np.exp(-alpha * (np.pi**2 / H**2 + 4 * np.pi**2 / Lx**2) * t_end)
        errors.append(np.abs(T - decay * shape).max())
    assert order(errors)[0] == pytest.approx(2.0, abs=0.1)


def theta_and_operator(y, xi, H, Lx, strain, alpha):
    """A smooth test function periodic in xi, zero on the walls, and the exact anisotropic operator
    alpha [(1 + s^2) f_xixi - 2 s f_xiy + f_yy] applied to it: sum of a(y) b(xi) terms."""
    p, k = np.pi / H, 2 * np.pi / Lx
    Y, X = y[:, None], xi[None, :]
    terms = [  # (a, a', a'', b, b', b'')
        (np.sin(p * Y), p * np.cos(p * Y), -p**2 * np.sin(p * Y),
         np.sin(k * X), k * np.cos(k * X), -k**2 * np.sin(k * X)),
        (0.5 * np.sin(2 * p * Y), p * np.cos(2 * p * Y), -2 * p**2 * np.sin(2 * p * Y),
         np.cos(2 * k * X), -2 * k * np.sin(2 * k * X), -4 * k**2 * np.cos(2 * k * X)),
    ]
    f = sum(a * b for a, _, _, b, _, _ in terms)
    op = alpha * sum((1 + strain**2) * a * b2 - 2 * strain * a1 * b1 + a2 * b
                     for a, a1, a2, b, b1, b2 in terms)
    return f, op


def comoving_error(n, strain, code_strain=None):
    """Max interior error of comoving_rhs (run at code_strain, default strain) against the exact
    operator at strain. Running the code at -strain flips only its mixed term."""
    H, Lx, alpha = 1.0, 1.5, 0.7
    dx = H / (n - 1)
    nx = round(Lx / dx)
    f, op = theta_and_operator(np.arange(n) * dx, np.arange(nx) * dx, H, Lx, strain, alpha)
    out = np.full_like(f, np.nan)
    comoving_rhs(f, strain if code_strain is None else code_strain, dx, alpha, out)
    assert np.all(out[0] == 0.0) and np.all(out[-1] == 0.0)
    return np.abs(out[1:-1] - op[1:-1]).max()


def test_comoving_operator_is_second_order_and_its_mixed_sign_is_checked():
    errors = [comoving_error(n, 1.3) for n in (17, 33, 65)]
    assert np.all(order(errors) == pytest.approx(2.0, abs=0.1))
    # control: the same comparison with the mixed term's sign flipped fails by orders of magnitude
    assert comoving_error(33, 1.3, code_strain=-1.3) > 100 * errors[1]


def spectral_shift(T, shift_cells):
    """Each row j of periodic T evaluated at x - shift_cells[j] dx (exact for band-limited rows)."""
    k = np.fft.rfftfreq(T.shape[1]) * 2 * np.pi
    return np.fft.irfft(np.fft.rfft(T, axis=1) * np.exp(-1j * k[None, :] * shift_cells[:, None]),
                        n=T.shape[1], axis=1)


def couette_on_both_grids(n, H=1.0, Lx=1.0, gamma=2.0, alpha=0.02, t_end=1.0):
    """Max differences between the Eulerian (WENO5) solution of the Couette problem from
    sin(pi y / H) sin(2 pi x / Lx) and the co-moving one mapped by
    T(x, y) = theta(x - gamma t (y - H/2), y): with the derived sign of the mixed term, and flipped."""
    dx = H / (n - 1)
    nx = round(Lx / dx)
    y, x = np.arange(n) * dx, np.arange(nx) * dx
    T0 = np.sin(np.pi * y / H)[:, None] * np.sin(2 * np.pi * x / Lx)[None, :]
    u = gamma * (y - H / 2)
    dt_max = min(advective_limit(np.abs(u).max(), dx, WENO5), diffusive_limit(alpha, dx, 0.0),
                 diffusive_limit(alpha, dx, gamma * t_end))
    steps = int(np.ceil(t_end / (0.5 * dt_max)))
    dt = t_end / steps
    T = rk3(T0, eulerian(u, dx, alpha, WENO5), dt, steps)
    differences = []
    for sign in (1, -1):
        theta = rk3(T0, lambda th, t, out: comoving_rhs(th, sign * gamma * t, dx, alpha, out), dt, steps)
        differences.append(np.abs(spectral_shift(theta, u * t_end / dx) - T).max())
    return differences


def test_comoving_grid_matches_the_eulerian_grid():
    """The sign derived in comoving_rhs, against the independent Eulerian discretisation (strain 2
    at the end, amplitude 0.17): the two grids converge to each other at second order (measured
    0.0020 at n = 33, 0.00053 at n = 65), the flipped mixed term stays 0.2 away."""
    (right_33, wrong_33), (right_65, wrong_65) = couette_on_both_grids(33), couette_on_both_grids(65)
    assert order([right_33, right_65])[0] >= 1.8
    assert min(wrong_33, wrong_65) > 0.15 > 50 * right_33


@pytest.mark.parametrize("scheme", [MUSCL, WENO5])
def test_flux_form_conserves_each_row(scheme):
    rng = np.random.default_rng(1)
    T = rng.standard_normal((6, 37))
    u = np.array([0.0, 1.3, -0.4, 0.0, 2.0, 0.0])
    out = np.empty_like(T)
    advection_diffusion_rhs(T, u, 0.1, 0.0, scheme, out)
    assert np.abs(out[1:-1]).max() > 1.0  # something is advected
    assert np.abs(out.sum(axis=1)).max() < 1e-12 * np.abs(out).sum()


def five_point_laplacian(T, dx):
    lap = (np.roll(T, 1, axis=1) + np.roll(T, -1, axis=1) - 4 * T) / dx**2
    lap[1:-1] += (T[:-2] + T[2:]) / dx**2
    lap[[0, -1]] = 0.0
    return lap


@pytest.mark.parametrize("scheme", [MUSCL, WENO5])
def test_still_row_has_no_advection_and_diffusion_adds_the_laplacian(scheme):
    rng = np.random.default_rng(2)
    T = rng.standard_normal((5, 20))
    u = np.array([0.0, 0.0, 1.0, -1.0, 0.0])
    dx, alpha = 0.05, 0.3
    advect, full = np.empty_like(T), np.empty_like(T)
    advection_diffusion_rhs(T, u, dx, 0.0, scheme, advect)
    advection_diffusion_rhs(T, u, dx, alpha, scheme, full)
    assert np.all(advect[1] == 0.0) and np.all(advect[[0, -1]] == 0.0)
    assert np.all(np.abs(advect[2:4]).max(axis=1) > 1.0)
    assert np.allclose(full - advect, alpha * five_point_laplacian(T, dx), rtol=1e-13, atol=1e-10)


@pytest.mark.parametrize("scheme", [MUSCL, WENO5])
def test_negative_speed_upwinds_from_the_other_side(scheme):
    """Mirror symmetry: reflecting x (column i -> -i) and u together reflects out."""
    rng = np.random.default_rng(3)
    T = rng.standard_normal((5, 24))
    u = np.array([0.0, 1.0, -0.6, 0.3, 0.0])
    mirror = (-np.arange(24)) % 24
    out, out_mirror = np.empty_like(T), np.empty_like(T)
    advection_diffusion_rhs(T, u, 0.1, 0.2, scheme, out)
    advection_diffusion_rhs(np.ascontiguousarray(T[:, mirror]), -u, 0.1, 0.2, scheme, out_mirror)
    assert np.allclose(out_mirror, out[:, mirror], rtol=1e-14, atol=1e-12)
    assert not np.allclose(out_mirror, out, atol=1e-3)


@pytest.mark.parametrize("scheme, reach", [(MUSCL, 2), (WENO5, 3)])
def test_stencil_reaches_upwind_only(scheme, reach):
    """out[j, i] reads cells i - reach .. i + reach - 1 for u > 0 (interfaces i -/+ 1/2) and the
    mirror for u < 0: a change at i + reach is seen only by the row with u < 0."""
    nx, i = 40, 5  # sin is increasing around column 5 of 40: the limiter is inactive there
    T = np.tile(np.sin(2 * np.pi * np.arange(nx) / nx), (4, 1))
    u = np.array([0.0, 1.0, -1.0, 0.0])
    before, after = np.empty_like(T), np.empty_like(T)
    advection_diffusion_rhs(T, u, 0.1, 0.0, scheme, before)
    T[:, i + reach] += 1e-3
    advection_diffusion_rhs(T, u, 0.1, 0.0, scheme, after)
    assert after[1, i] == before[1, i]
    assert abs(after[2, i] - before[2, i]) > 1e-6


def square_wave(nx):
    x = np.arange(nx) / nx
    return ((x > 0.2) & (x < 0.55)).astype(float)


def extrema_excursion(scheme, cfl, nx=60, periods=1.0):
    """Largest excursion beyond [0, 1] and largest rise of the total variation over the steps of a
    square wave advected on rows of speed +1 and -1 at the given CFL number."""
    T = np.zeros((4, nx))
    T[1:3] = square_wave(nx)
    dx = 1.0 / nx
    dt = cfl * dx
    steps = int(round(periods / dt))
    worst = {"excursion": 0.0, "tv_rise": 0.0, "tv": np.abs(np.diff(T[1:3], append=T[1:3, :1])).sum(1)}

    def check(T):
        worst["excursion"] = max(worst["excursion"], T[1:3].max() - 1.0, -T[1:3].min())
        tv = np.abs(np.diff(T[1:3], append=T[1:3, :1])).sum(1)
        worst["tv_rise"] = max(worst["tv_rise"], (tv - worst["tv"]).max())
        worst["tv"] = tv

    rk3(T, eulerian(np.array([0.0, 1.0, -1.0, 0.0]), dx, 0.0, scheme), dt, steps, check)
    return worst["excursion"], worst["tv_rise"]


def test_muscl_mc_is_tvd_at_its_cfl():
    excursion, tv_rise = extrema_excursion(MUSCL, CFL[MUSCL])
    assert excursion < 1e-13 and tv_rise < 1e-12
    # controls: WENO5 (not TVD) creates new extrema on the same square wave (measured 2e-3), and
    # so does MUSCL-MC beyond the TVD bound nu <= 1/2 (measured 3.2e-5 at CFL 0.8, 8.6e-3 at 1.0)
    assert extrema_excursion(WENO5, CFL[MUSCL])[0] > 1e-6
    assert extrema_excursion(MUSCL, 0.8)[0] > 1e-6


def weno5_symbol(nx):
    """Eigenvalues lambda(theta_m) dx / u of the WENO5 RHS linearised about T = 0 (amplitude 1e-9:
    the smoothness indicators ~1e-18 << eps, so the weights are the linear ones), u = 1."""
    x = np.arange(nx)
    u = np.array([0.0, 1.0, 1.0, 0.0])
    symbol = []
    for m in range(nx):
        T = np.zeros((4, nx))
        T[1] = 1e-9 * np.cos(2 * np.pi * m * x / nx)
        T[2] = 1e-9 * np.sin(2 * np.pi * m * x / nx)
        out = np.empty_like(T)
        advection_diffusion_rhs(T, u, 1.0, 0.0, WENO5, out)
        symbol.append((out[1, 0] + 1j * out[2, 0]) / 1e-9)  # mode e^{i theta x}: cos + i sin
    return np.array(symbol)


def test_weno5_cfl_is_within_the_measured_linear_stability_limit():
    symbol = weno5_symbol(64)
    # the linear fifth-order upwind flux (2, -13, 47, 27, -3)/60 has this symbol exactly
    assert np.allclose(symbol, upwind5_symbol(2 * np.pi * np.arange(64) / 64), atol=1e-6)
    assert symbol.real.max() < 1e-9  # dissipative: no growing mode
    nu = ssp_rk3_cfl_limit(symbol)
    assert 1.3 < nu < 1.5  # measured 1.43 (the known linear limit of WENO5 + RK3)
    assert CFL[WENO5] <= 0.6 * nu
    assert advective_limit(2.0, 0.1, WENO5) == pytest.approx(CFL[WENO5] * 0.05)
    assert advective_limit(0.0, 0.1, MUSCL) == np.inf


def comoving_matrix(n, nx, strain, alpha, dx):
    """The matrix of comoving_rhs on the interior rows, column by column."""
    size = (n - 2) * nx
    A = np.empty((size, size))
    T, out = np.zeros((n, nx)), np.empty((n, nx))
    for c in range(size):
        T[1:-1].flat[c] = 1.0
        comoving_rhs(T, strain, dx, alpha, out)
        A[:, c] = out[1:-1].ravel()
        T[1:-1].flat[c] = 0.0
    return A


@pytest.mark.parametrize("strain", [0.0, 0.7, 3.0])
def test_diffusive_limit_bounds_the_measured_spectrum(strain):
    """At s = 0 comoving_rhs is the 5-point Laplacian of advection_diffusion_rhs (u = 0). Its matrix
    is symmetric negative semi-definite and its spectral radius is below the bound rho of
    diffusive_limit, which is tight to within the factor measured here."""
    n, nx, alpha, dx = 13, 12, 0.3, 0.1
    A = comoving_matrix(n, nx, strain, alpha, dx)
    assert np.allclose(A, A.T, rtol=0, atol=1e-12 * np.abs(A).max())
    eig = np.linalg.eigvalsh(A)
    rho = SSP_RK3_INTERVAL / diffusive_limit(alpha, dx, strain)
    assert eig.max() < 1e-10 * rho
    assert 0.8 * rho < -eig.min() <= rho
    if strain == 0.0:
        T = np.random.default_rng(4).standard_normal((n, nx))
        a, b = np.empty_like(T), np.empty_like(T)
        comoving_rhs(T, 0.0, dx, alpha, a)
        advection_diffusion_rhs(T, np.zeros(n), dx, alpha, WENO5, b)
        assert np.allclose(a, b, rtol=1e-13, atol=1e-11)
