"""The spectral reference of the cellular scene (sphstudy.methods.spectral) against independent checks: the
stencil against numpy's FFT product, the initial coefficients against sampled Gaussians, pure
diffusion against the exact diffusing Gaussian, the PDE residual at random points (and a wrong
velocity failing it), conservation, self-convergence in N and dt, and the evaluation against the
inverse FFT and a brute-force sum."""
import math
import tracemalloc

import numpy as np
import pytest

from sphstudy.methods import spectral as sp
from sphstudy.methods import spectral_rules as rules

L, U0, ALPHA, SIGMA0, C0X, C0Y = 20.0, 1.0, 0.02, 1.5, 5.0, 7.5  # small, well resolved at N = 128
K0 = 2.0 * math.pi / L
SCENE = (L, U0, ALPHA, SIGMA0, C0X, C0Y)


def random_points(count, seed=3):
    rng = np.random.default_rng(seed)
    return rng.uniform(0.0, L, count), rng.uniform(0.0, L, count)


def random_coefficients(N, seed=0):
    """The rfft2 coefficients of a random real field, the Nyquist row and column zeroed."""
    C = np.fft.rfft2(np.random.default_rng(seed).standard_normal((N, N))) / N**2
    C[N // 2, :] = 0.0
    C[:, N // 2] = 0.0
    return C


def velocity(x, y, speed=U0, v_sign=1.0):
    return (speed * np.sin(K0 * x) * np.cos(K0 * y), -v_sign * speed * np.cos(K0 * x) * np.sin(K0 * y))


def periodic_gaussian(x, y, sigma2, images=3):
    """The periodic Gaussian of variance sigma2 (cm2) at (C0X, C0Y), amplitude SIGMA0^2 / sigma2."""
    total = np.zeros(np.shape(x))
    for i in range(-images, images + 1):
        for j in range(-images, images + 1):
            total += np.exp(-((x - C0X + i * L) ** 2 + (y - C0Y + j * L) ** 2) / (2.0 * sigma2))
    return SIGMA0**2 / sigma2 * total


@pytest.mark.parametrize("N", [48, 64])
def test_stencil_is_the_pseudo_spectral_product(N):
    """The 4-point stencil equals -(u . grad T) formed on the grid with numpy's FFT, the product's
    Nyquist modes dropped: the product of the retained modes (|m| <= N/2 - 1) and u (|m| = 1) reaches
    |m| = N/2 at most, which aliases onto the Nyquist modes only, so the two agree to round-off."""
    C = random_coefficients(N)
    full = sp.full_coefficients(C)
    m = np.fft.fftfreq(N, 1.0 / N)
    x = np.arange(N) * L / N
    X, Y = np.meshgrid(x, x, indexing="ij")
    Tx = np.fft.ifft2(1j * K0 * m[:, None] * full).real * N * N
    Ty = np.fft.ifft2(1j * K0 * m[None, :] * full).real * N * N
    ux, uy = velocity(X, Y, speed=1.3)
    product = np.fft.rfft2(-(ux * Tx + uy * Ty)) / N**2
    product[N // 2, :] = 0.0
    product[:, N // 2] = 0.0
    stencil = sp.advection_term(C, L, 1.3)
    assert np.max(np.abs(stencil - product)) < 1e-13 * np.max(np.abs(product))


def test_initial_coefficients_are_the_sampled_periodic_gaussian():
    """The exact coefficients equal the FFT of the sampled periodic Gaussian to 1e-15 of A (the
    samples alias the modes beyond N/2, of size exp(-(sigma0 k0 N / 2)^2 / 2), nothing here)."""
    N = 64
    x = np.arange(N) * L / N
    X, Y = np.meshgrid(x, x, indexing="ij")
    sampled = np.fft.rfft2(periodic_gaussian(X, Y, SIGMA0**2)) / N**2
    sampled[N // 2, :] = 0.0
    sampled[:, N // 2] = 0.0
    assert np.max(np.abs(sp.initial_coefficients(L, SIGMA0, C0X, C0Y, N) - sampled)) < 1e-15


def test_diffusion_alone_is_the_exact_diffusing_gaussian():
    """U0 = 0: sigma^2 = sigma0^2 + 2 alpha t, amplitude sigma0^2 / sigma^2, at random points, to
    round-off by the direct sum of every mode and within EVAL_TOL by evaluate (truncated, NUFFT)."""
    times = [0.0, 1.0, 4.0]
    solution = sp.solve(L, 0.0, 0.3, SIGMA0, C0X, C0Y, 64, times)
    x, y = random_points(300)
    for k, t in enumerate(times):
        exact = periodic_gaussian(x, y, SIGMA0**2 + 2.0 * 0.3 * t)
        assert np.max(np.abs(sp.evaluate_exactly(solution, k, x, y, tol=0.0) - exact)) < 1e-14
        assert np.max(np.abs(sp.evaluate(solution, k, x, y) - exact)) < sp.EVAL_TOL


def test_heat_is_conserved_exactly():
    """The mean coefficient (the heat / L^2 = 2 pi sigma0^2 / L^2) never changes, to the last bit,
    and the mean of the node values is it."""
    solution = sp.solve(*SCENE, 64, [1.0, 3.0, 6.0])
    mean = 2.0 * math.pi * SIGMA0**2 / L**2
    assert np.all(solution.coefficients[:, 0, 0] == sp.initial_coefficients(L, SIGMA0, C0X, C0Y, 64)[0, 0])
    assert solution.coefficients[0, 0, 0] == pytest.approx(mean, rel=1e-15)
    assert np.mean(sp.grid_values(solution, 2, 64)) == pytest.approx(mean, rel=1e-13)


def residual(solution, x, y, speed=U0, v_sign=1.0, h=1e-2):
    """max |dT/dt + u . grad T - alpha lap T| over the points at the middle of the solution's five
    output times t - 2h .. t + 2h, relative to the largest of the three terms there: dT/dt by
    the fourth-order central difference, the gradient and Laplacian from the series."""
    def T(k, derivative=(0, 0)):
        return sp.evaluate(solution, k, x, y, derivative, tol=0.0)

    dTdt = (-T(4) + 8.0 * T(3) - 8.0 * T(1) + T(0)) / (12.0 * h)
    ux, uy = velocity(x, y, speed, v_sign)
    advection = ux * T(2, (1, 0)) + uy * T(2, (0, 1))
    diffusion = ALPHA * (T(2, (2, 0)) + T(2, (0, 2)))
    scale = max(np.max(np.abs(term)) for term in (dTdt, advection, diffusion))
    return np.max(np.abs(dTdt + advection - diffusion)) / scale


def five_times(t, h=1e-2):
    return [t - 2 * h, t - h, t, t + h, t + 2 * h]


@pytest.fixture(scope="module")
def near_three_seconds():
    return sp.solve(*SCENE, 128, five_times(3.0))


def test_pde_residual_is_small(near_three_seconds):
    """The solution satisfies the PDE at random points to 1e-8 of its terms (the difference in time
    contributes about 6e-10, the solution's own error less)."""
    assert residual(near_three_seconds, *random_points(400)) < 1e-8


@pytest.mark.parametrize("wrong", ["solved with U0 10 % too large", "checked with v's sign flipped"])
def test_pde_residual_fails_with_a_wrong_velocity(near_three_seconds, wrong):
    """The control: the same residual check fails (by far) when the velocity is wrong, so a wrong
    stencil could not pass it."""
    x, y = random_points(400)
    if wrong.startswith("solved"):
        solution = sp.solve(L, 1.1 * U0, ALPHA, SIGMA0, C0X, C0Y, 128, five_times(3.0))
        assert residual(solution, x, y) > 1e-2
    else:
        assert residual(near_three_seconds, x, y, v_sign=-1.0) > 1e-2


def test_converges_spectrally_in_N():
    """At a fixed dt, max |T_N - T_2N| at random points falls faster than geometrically (each
    doubling gains more than the last) down to below 1e-6 at N = 64."""
    x, y = random_points(200)
    values = [sp.evaluate(sp.solve(*SCENE, N, [4.0], dt=0.05), 0, x, y) for N in (16, 32, 64, 128)]
    differences = [np.max(np.abs(a - b)) for a, b in zip(values, values[1:])]
    assert differences[2] < 1e-6
    assert differences[0] / differences[1] > 10.0
    assert differences[1] / differences[2] > differences[0] / differences[1]


def test_converges_at_fourth_order_in_dt():
    """IF-RK4 at N = 64: max |T_dt - T_dt/2| falls by 2^4 per halving (order within 0.3 of 4)."""
    x, y = random_points(200)
    values = [sp.evaluate(sp.solve(*SCENE, 64, [2.0, 4.0], dt=dt), 1, x, y) for dt in (0.2, 0.1, 0.05, 0.025)]
    differences = [np.max(np.abs(a - b)) for a, b in zip(values, values[1:])]
    orders = np.log2(np.array(differences[:-1]) / np.array(differences[1:]))
    assert np.all(np.abs(orders - 4.0) < 0.3), orders


def test_default_step_is_stable_accurate_and_divides_the_outputs():
    """step_rule's dt is within CFL / (sqrt(2) U0 k_max), it and 2 dt divide every output time, the
    solution at it is within 1e-7 of the one at dt / 2; a dt that does not divide is refused."""
    times = [0.75, 2.0, 4.5]
    dt = rules.step_rule(L, U0, 64, times)
    assert dt <= rules.CFL / (math.sqrt(2.0) * U0 * K0 * 31) * (1 + 1e-12)
    for step in (dt, 2 * dt):  # 2 dt: converged_error's
        assert np.allclose(np.array(times) / step, np.rint(np.array(times) / step), rtol=0, atol=1e-9)
    x, y = random_points(200)
    coarse, fine = (sp.solve(*SCENE, 64, times, d) for d in (dt, dt / 2))
    assert max(np.max(np.abs(sp.evaluate(coarse, k, x, y) - sp.evaluate(fine, k, x, y)))
               for k in range(3)) < 1e-7
    with pytest.raises(ValueError, match="does not divide"):
        sp.solve(*SCENE, 64, times, 0.3)


def test_advective_limit_is_stable():
    """Without diffusion the truncated advection is skew-adjoint: at dt = advective_limit RK4 keeps
    the field's energy (sum of |C|^2 over both half-planes) from growing over 400 steps."""
    N = 32
    dt = rules.advective_limit(L, U0, N)
    solution = sp.solve(L, U0, 0.0, SIGMA0, C0X, C0Y, N, [100 * dt, 400 * dt], dt)
    weight = np.where(np.arange(N // 2 + 1) > 0, 2.0, 1.0)
    start = sp.initial_coefficients(L, SIGMA0, C0X, C0Y, N)
    energies = [np.sum(weight * np.abs(C) ** 2) for C in (start, *solution.coefficients)]
    assert np.all(np.diff(energies) <= 1e-15 * energies[0])
    assert energies[-1] > 0.5 * energies[0]
    with pytest.raises(ValueError, match="even"):
        sp.solve(*SCENE, 33, [1.0])


def test_evaluate_at_the_nodes_is_grid_values():
    """The direct sum at the nodes equals grid_values (the inverse FFT at n = N, folded onto n
    modes otherwise) at n = N, N/2, 3N/2."""
    solution = sp.Solution(L, U0, ALPHA, SIGMA0, C0X, C0Y, 32, 0.1, np.array([0.0]),
                           random_coefficients(32)[None])
    for n in (32, 16, 48):
        x = np.arange(n) * L / n
        X, Y = np.meshgrid(x, x, indexing="ij")
        nodes = sp.grid_values(solution, 0, n)
        assert np.max(np.abs(sp.evaluate_exactly(solution, 0, X, Y, tol=0.0) - nodes)) < 1e-13


def test_evaluate_is_the_direct_sum():
    """evaluate_exactly equals sum_{m,n} C[m, n] exp(i k0 (m x + n y)) over the full coefficient
    array at random points; its derivative equals a central difference of it; with a tolerance,
    the change stays below the dropped sum ``truncation`` reports."""
    N = 16
    C = random_coefficients(N, seed=5)
    C *= np.exp(-0.2 * np.add.outer(np.fft.fftfreq(N, 1.0 / N) ** 2, np.arange(N // 2 + 1) ** 2))
    solution = sp.Solution(L, U0, ALPHA, SIGMA0, C0X, C0Y, N, 0.1, np.array([0.0]), C[None])
    x, y = random_points(50)
    m = np.fft.fftfreq(N, 1.0 / N)
    full = sp.full_coefficients(C)
    direct = np.array([np.sum(full * np.exp(1j * K0 * np.add.outer(m * xp, m * yp))) for xp, yp in zip(x, y)])
    assert np.max(np.abs(direct.imag)) < 1e-15
    assert np.max(np.abs(sp.evaluate_exactly(solution, 0, x, y, tol=0.0) - direct.real)) < 1e-14
    h = 1e-4
    above, below = (sp.evaluate_exactly(solution, 0, x, y + d, tol=0.0) for d in (h, -h))
    central = (above - below) / (2 * h)
    derivative = sp.evaluate_exactly(solution, 0, x, y, (0, 1), tol=0.0)
    assert np.max(np.abs(derivative - central)) < 1e-8 * np.max(np.abs(derivative))
    m_lo, m_hi, n_hi, dropped = sp.truncation(solution, 0, 1e-3)
    assert 0 < dropped <= 1e-3 and (m_hi - m_lo + 1) * (n_hi + 1) < N * (N // 2 + 1)
    assert np.max(np.abs(sp.evaluate_exactly(solution, 0, x, y, tol=1e-3) - direct.real)) <= dropped


@pytest.mark.parametrize("derivative", [(0, 0), (1, 0), (0, 2)])
def test_nufft_evaluation_is_the_direct_sum(near_three_seconds, derivative):
    """evaluate (finufft) equals evaluate_exactly on the same kept modes within NUFFT_TOLERANCE of
    the kept terms' |sum| (finufft's accuracy is relative to it), at 2,000 random points."""
    x, y = random_points(2000, seed=11)
    m_lo, m_hi, n_hi, _ = sp.truncation(near_three_seconds, 2, derivative=derivative)
    m = np.arange(m_lo, m_hi + 1) % near_three_seconds.N
    scale = np.sum(np.abs(sp._weighted(near_three_seconds, 2, derivative)[m, :n_hi + 1]))
    fast = sp.evaluate(near_three_seconds, 2, x, y, derivative)
    exact = sp.evaluate_exactly(near_three_seconds, 2, x, y, derivative)
    assert np.max(np.abs(fast - exact)) <= 10 * sp.NUFFT_TOLERANCE * scale


def test_converged_error_bounds_the_error():
    """converged_error's estimates bound the solution's actual error against N = 2N and dt = dt/2
    at the same points (here a coarse N = 32 and a large dt, so both errors are measurable)."""
    x, y = random_points(100)
    solution = sp.solve(*SCENE, 32, [2.0, 4.0], dt=0.1)
    finer_N = sp.solve(*SCENE, 64, [2.0, 4.0], dt=0.1)
    finer_dt = sp.solve(*SCENE, 32, [2.0, 4.0], dt=0.05)
    for k, (space, time) in enumerate(sp.converged_error(solution, x, y)):
        T = sp.evaluate(solution, k, x, y)
        assert np.max(np.abs(T - sp.evaluate(finer_N, k, x, y))) <= space
        assert np.max(np.abs(T - sp.evaluate(finer_dt, k, x, y))) <= time


def test_converged_error_halves_dt_when_doubling_does_not_divide():
    """With dt = 1/3 s (2 dt does not divide 1 s) the time estimate is |T_dt - T_dt/2|."""
    x, y = random_points(50)
    solution = sp.solve(*SCENE, 32, [1.0], dt=1.0 / 3.0)
    half_step = sp.solve(*SCENE, 32, [1.0], dt=1.0 / 6.0)
    (_, time), = sp.converged_error(solution, x, y)
    expected = np.max(np.abs(sp.evaluate(solution, 0, x, y) - sp.evaluate(half_step, 0, x, y)))
    assert time == pytest.approx(expected, rel=1e-12)


def test_resolution_reproduces_the_prototype():
    """The prototype's converged references: Pe 1000 (alpha 1e-3) to 20 s needs N = 1024, Pe 1e4 to
    10 s N = 2048; N is a power of two >= 64, and the filaments thin to the Batchelor scale."""
    assert rules.resolution(20.0, 1.0, 1e-3, 1.0, 20.0)[0] == 1024
    assert rules.resolution(20.0, 1.0, 1e-4, 1.0, 10.0)[0] == 2048
    N, dt = rules.resolution(20.0, 1.0, 1.0, 1.0, 1.0)
    assert N == rules.SMALLEST_N and dt == rules.step_rule(20.0, 1.0, N, [1.0])
    batchelor = math.sqrt(1e-4 / (1.0 * 2.0 * math.pi / 20.0))
    assert rules.filament_width(200.0, 20.0, 1.0, 1e-4, 1.0) == pytest.approx(batchelor, rel=1e-12)


def test_refusal_at_planning():
    """A case whose N exceeds MAX_N, or whose memory exceeds the machine's, is refused with a
    reason; the defaults at Pe 1000 fit."""
    assert rules.refusal(20.0, 1.0, 1e-3, 1.0, 20.0, 3) is None
    assert "MAX_N" in rules.refusal(20.0, 1.0, 1e-5, 1.0, 20.0, 3)
    assert "GB" in rules.refusal(20.0, 1.0, 1e-3, 1.0, 20.0, 3, memory=1e6)


def test_memory_estimate_bounds_a_reference_and_its_error_estimate():
    """The peak memory numpy allocates (tracemalloc) for a solve and its converged_error at 16,384
    points stays within memory_bytes (and holds at least the two solves' stored coefficients)."""
    x, y = random_points(16_384)
    tracemalloc.start()
    try:
        solution = sp.solve(*SCENE, 256, [1.0, 2.0], dt=0.05)
        sp.converged_error(solution, x, y)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert 2 * solution.coefficients.nbytes < peak <= rules.memory_bytes(256, 2)
