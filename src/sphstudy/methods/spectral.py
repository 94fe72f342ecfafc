"""Fourier pseudo-spectral reference for the cellular scene: a unit Gaussian spot carried by the
Taylor-Green cells and diffusing (units: cm, s, T in units of A on a zero background).

PDE on the periodic box [0, L)^2: T_t + u . grad T = alpha lap T with
u = (U0 sin(k0 x) cos(k0 y), -U0 cos(k0 x) sin(k0 y)), k0 = 2 pi / L.

Coefficients. T = sum_{m,n} C[m, n] exp(i k0 (m x + n y)), kept in numpy's rfft2 layout: array
shape (N, N/2 + 1), row i is m = i (i < N/2) or i - N, column j is n = j >= 0 (C[-m, -n] =
conj C[m, n] gives the rest), so ``irfft2(C N^2)`` is T at the nodes (i L/N, j L/N). The retained
modes are |m|, |n| <= N/2 - 1: the Nyquist row and column hold zeros throughout.

Initial data. The periodic Gaussian (images summed) has the exact coefficients
C[m, n] = (2 pi sigma0^2 / L^2) exp(-sigma0^2 k0^2 (m^2 + n^2) / 2) exp(-i k0 (m c0x + n c0y))
(Poisson summation: the continuous transform of one Gaussian; no aliasing).

Advection as a stencil. u has the four modes (+-1, +-1), so, div u being 0,
(u . grad T)^[m, n] = (k0 U0 / 4) sum_{s, r = +-1} (s m - r n) C[m - s, n - r],
a 4-point stencil in mode index (``advection_term``). It is the exact Galerkin truncation: the
product of u with the retained modes is computed exactly and the modes it makes outside the
retained set (one beyond its edge) are dropped. Nothing passes through a grid, so nothing aliases
and no 2/3 rule is needed. The truncated operator stays skew-adjoint (no energy from advection)
and never touches C[0, 0]: the mean (the heat, 2 pi sigma0^2 / L^2) is constant to the last bit.

Time stepping. Diffusion by the integrating factor exp(-alpha k^2 t) (exact), advection by classical
RK4 on the factored equation (Lawson's IF-RK4); ``spectral_rules.step_rule`` gives dt from the
advective CFL of the highest retained wave number.

Evaluation. ``evaluate`` sums the series exactly at arbitrary points (complex-exponential matrices
in chunks), after dropping the outer modes whose |coefficient| sum is below a tolerance: that sum
bounds the error at every point (``truncation``). Never by interpolating a grid.

Resolution. ``spectral_rules`` picks N and dt and says whether a reference fits this machine,
before any solve; ``converged_error`` estimates a solution's error by solving again at N/2 and at
2 dt.
"""
import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..common import jit_cache  # noqa: F401  (first: sets numba's cache folder before any @njit)
from .spectral_rules import CHUNK_VALUES, step_rule

# Sum of the dropped |coefficients| ``evaluate`` allows (units of A): the bound of its error.
EVAL_TOL = 1e-10
# The non-uniform FFT's relative tolerance in ``evaluate`` (of the sum of the kept terms' sizes).
NUFFT_TOLERANCE = 1e-13


@dataclass
class Solution:
    """The spectral solution at the output times: ``coefficients[k]`` (rfft2 layout, see the module
    docstring) is T at ``times[k]`` (s); the parameters it was solved with (cm, s, cm2 s^-1)."""
    L: float
    U0: float
    alpha: float
    sigma0: float
    c0x: float
    c0y: float
    N: int
    dt: float
    times: np.ndarray
    coefficients: np.ndarray


def mode_numbers(N):
    """(m, n): the integer wave numbers of the rows (N, fft order) and columns (N/2 + 1, >= 0)."""
    return np.fft.fftfreq(N, 1.0 / N).astype(np.int64), np.arange(N // 2 + 1)


def initial_coefficients(L, sigma0, c0x, c0y, N):
    """Exact Fourier coefficients of the periodic unit Gaussian spot of width sigma0 (cm) centred at
    (c0x, c0y) (cm), rfft2 layout, the Nyquist row and column zero: a product of 1-D factors
    (sqrt(2 pi) sigma0 / L) exp(-(sigma0 k0 m)^2 / 2) exp(-i k0 m c0)."""
    k0 = 2.0 * math.pi / L
    m, n = mode_numbers(N)

    def factor(modes, centre):
        return (math.sqrt(2.0 * math.pi) * sigma0 / L * np.exp(-0.5 * (sigma0 * k0 * modes) ** 2)
                * np.exp(-1j * k0 * modes * centre))

    C = factor(m, c0x)[:, None] * factor(n, c0y)[None, :]
    C[N // 2, :] = 0.0
    C[:, N // 2] = 0.0
    return C


@njit(cache=True)
def _advection_row(X, i, rate, row):
    """row[j] = rate sum_{s, r = +-1} (s m - r n) X[m - s, n - r] for row i of the rfft2 layout
    (N, N/2 + 1), m its wave number and n = j; rate = -k0 U0 / 4 gives -(u . grad T)^. Column
    n = -1 is read as conj X[-m, 1]; the Nyquist row and column of X must be zero, and
    row[N/2] is written zero. Pairing the terms, the sum is
    (m - n) (X[m-1, n-1] - X[m+1, n+1]) + (m + n) (X[m-1, n+1] - X[m+1, n-1])."""
    N = X.shape[0]
    h = N // 2
    m = float(i if i < h else i - N)
    up, down = (i + 1) % N, (i - 1) % N
    below, above = X[down], X[up]
    below_left, above_left = X[(N - down) % N, 1].conjugate(), X[(N - up) % N, 1].conjugate()
    row[0] = rate * m * (below_left - above[1] + below[1] - above_left)
    for j in range(1, h):
        n = float(j)
        row[j] = rate * ((m - n) * (below[j - 1] - above[j + 1]) + (m + n) * (below[j + 1] - above[j - 1]))
    row[h] = 0.0


@njit(cache=True)
def _advection(C, rate, out):
    """out = ``_advection_row`` of every row of C; the Nyquist row is written zero."""
    h = C.shape[0] // 2
    for i in range(C.shape[0]):
        _advection_row(C, i, rate, out[i])
    out[h, :] = 0.0


@njit(cache=True)
def _stage(X, C, acc, out, ex, ey, ex_half, ey_half, dt, rate, stage, a):
    """Stage ``stage`` (0..3) of one IF-RK4 (Lawson) step on C, row by row: a = the right-hand
    side at the stage input X (``_advection_row``; a is a row's work array), then pointwise, with
    E = ex ey = exp(-alpha k^2 dt) and E_h = exp(-alpha k^2 dt / 2) (separable in m and n):
    stage 0: out = E_h (C + dt/2 a), acc = E a;  1: out = E_h C + dt/2 a, acc += 2 E_h a;
    2: out = E C + dt E_h a, acc += 2 E_h a;  3: C = E C + dt/6 (acc + a) (out unused).
    X is never written: not out, nor C at stage 3 (its neighbours are read after their points)."""
    N, M = C.shape
    for i in range(N):
        if i == N // 2:
            continue
        _advection_row(X, i, rate, a)
        if stage == 0:
            for j in range(M):
                out[i, j] = ex_half[i] * ey_half[j] * (C[i, j] + 0.5 * dt * a[j])
                acc[i, j] = ex[i] * ey[j] * a[j]
        elif stage == 1:
            for j in range(M):
                out[i, j] = ex_half[i] * ey_half[j] * C[i, j] + 0.5 * dt * a[j]
                acc[i, j] += 2.0 * ex_half[i] * ey_half[j] * a[j]
        elif stage == 2:
            for j in range(M):
                out[i, j] = ex[i] * ey[j] * C[i, j] + dt * ex_half[i] * ey_half[j] * a[j]
                acc[i, j] += 2.0 * ex_half[i] * ey_half[j] * a[j]
        else:
            for j in range(M):
                C[i, j] = ex[i] * ey[j] * C[i, j] + dt / 6.0 * (acc[i, j] + a[j])


@njit(cache=True)
def _lawson_rk4(C, ex, ey, ex_half, ey_half, dt, rate, steps, w_a, w_b, acc):
    """``steps`` steps of IF-RK4 (Lawson) in place on C (``_stage``); w_a, w_b, acc are work
    arrays of C's shape whose Nyquist row and column are zero."""
    a = np.zeros(C.shape[1], dtype=np.complex128)
    # The stages as int64 variables: literal 0..3 would compile _stage once per literal.
    first, second, third, fourth = np.int64(0), np.int64(1), np.int64(2), np.int64(3)
    for _ in range(steps):
        _stage(C, C, acc, w_a, ex, ey, ex_half, ey_half, dt, rate, first, a)
        _stage(w_a, C, acc, w_b, ex, ey, ex_half, ey_half, dt, rate, second, a)
        _stage(w_b, C, acc, w_a, ex, ey, ex_half, ey_half, dt, rate, third, a)
        _stage(w_a, C, acc, w_b, ex, ey, ex_half, ey_half, dt, rate, fourth, a)


def advection_term(C, L, U0):
    """-(u . grad T)^ of the coefficients C (rfft2 layout, Nyquist row and column zero) by the
    4-point stencil: the right-hand side's advection (cm, cm/s; T units per s)."""
    C = np.ascontiguousarray(C, dtype=complex)
    out = np.empty_like(C)
    _advection(C, -0.5 * math.pi * U0 / L, out)  # -k0 U0 / 4
    return out


def _check_grid(N):
    if N < 8 or N % 2:
        raise ValueError(f"N = {N!r}: the spectral solution needs N even, >= 8")


def _divides(dt, times):
    """Whether dt (s) divides every one of ``times`` (s), to 1e-9 relative."""
    steps = np.rint(np.asarray(times) / dt)
    return bool(np.all(np.abs(steps * dt - times) <= 1e-9 * np.maximum(times, 1.0)))


def solve(L, U0, alpha, sigma0, c0x, c0y, N, times, dt=None):
    """The spectral solution of the unit spot (sigma0, centre (c0x, c0y), cm) in the cells of
    speed U0 (cm/s), diffusivity alpha (cm2/s), box L (cm), on N x N modes (N even; a reference's
    is a power of two, ``resolution``) at the output ``times`` (s, increasing, >= 0), with step
    dt (s; default ``step_rule``; it must divide every output time)."""
    _check_grid(N)
    times = np.asarray(times, dtype=float)
    if times.ndim != 1 or times.size == 0 or times[0] < 0 or np.any(np.diff(times) <= 0):
        raise ValueError(f"times = {times!r}: need increasing output times >= 0 s")
    dt = step_rule(L, U0, N, times) if dt is None else float(dt)
    if not _divides(dt, times):
        raise ValueError(f"dt = {dt!r} s does not divide the output times {times.tolist()}")
    steps = np.rint(times / dt).astype(np.int64)
    k0 = 2.0 * math.pi / L
    m, n = mode_numbers(N)
    ex, ey = np.exp(-alpha * (k0 * m) ** 2 * dt), np.exp(-alpha * (k0 * n) ** 2 * dt)
    C = initial_coefficients(L, sigma0, c0x, c0y, N)
    w_a, w_b, acc = (np.zeros_like(C) for _ in range(3))
    out = np.empty((times.size, *C.shape), dtype=complex)
    done = 0
    for index, target in enumerate(steps):
        _lawson_rk4(C, ex, ey, np.sqrt(ex), np.sqrt(ey), dt, -0.25 * k0 * U0, int(target - done),
                    w_a, w_b, acc)
        done = target
        out[index] = C
    return Solution(L=float(L), U0=float(U0), alpha=float(alpha), sigma0=float(sigma0), c0x=float(c0x),
                    c0y=float(c0y), N=int(N), dt=dt, times=times, coefficients=out)


def _weighted(solution, k, derivative):
    """The coefficients at output k as the half-plane sum's terms: times 2 for n >= 1 (their
    conjugate partners), times (i k0 m)^a (i k0 n)^b for the derivative (a, b)."""
    k0 = 2.0 * math.pi / solution.L
    m, n = mode_numbers(solution.N)
    a, b = derivative
    weight = np.where(n > 0, 2.0, 1.0) * (1j * k0 * n) ** b
    return solution.coefficients[k] * ((1j * k0 * m) ** a)[:, None] * weight[None, :]


def _box(W, tol):
    """(m_lo, m_hi, n_hi, dropped): the box of modes m_lo..m_hi, 0..n_hi kept by peeling outer rows
    and columns of |W| (rows in fft order), the smallest sum first, while the dropped sum <= tol."""
    N = W.shape[0]
    A = np.fft.fftshift(np.abs(W), axes=0)  # row r is m = r - N/2
    rows = np.cumsum(A, axis=1)  # rows[r, j]: row r's sum over columns 0..j
    cols = np.vstack([np.zeros((1, A.shape[1])), np.cumsum(A, axis=0)])  # cols[r, j]: rows < r
    lo, hi, top, dropped = 0, N - 1, A.shape[1] - 1, 0.0
    while lo < hi and top > 0:
        costs = (rows[lo, top], rows[hi, top], cols[hi + 1, top] - cols[lo, top])
        side = int(np.argmin(costs))
        if dropped + costs[side] > tol:
            break
        dropped += costs[side]
        if side == 0:
            lo += 1
        elif side == 1:
            hi -= 1
        else:
            top -= 1
    return lo - N // 2, hi - N // 2, top, dropped


def truncation(solution, k, tol=EVAL_TOL, derivative=(0, 0)):
    """(m_lo, m_hi, n_hi, dropped): the modes ``evaluate`` keeps at output k (m_lo <= m <= m_hi,
    0 <= n <= n_hi) and the sum of the dropped terms' |coefficients| (<= tol), which bounds
    |T - T_kept| at every point (units of A, or of the derivative)."""
    return _box(_weighted(solution, k, derivative), tol)


def evaluate(solution, k, x, y, derivative=(0, 0), tol=EVAL_TOL):
    """T (or its derivative d^a/dx^a d^b/dy^b, ``derivative`` = (a, b)) at output k at the points
    (x, y) (cm, any shape): the Fourier series Re sum_m sum_{n >= 0} w_n C[m, n] e^{i k0 m x}
    e^{i k0 n y} there, without the outer modes ``truncation`` drops (their sum, <= tol, bounds
    that error), by a type-2 non-uniform FFT (finufft, to NUFFT_TOLERANCE of the kept terms'
    sum): the same sum as ``evaluate_exactly``'s, in O(points + modes log modes) where the exact
    sum costs points x modes (tests/test_spectral.py compares them)."""
    import finufft  # here, not above: a case's planning and reading never needs it

    x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    block, m_lo = _kept(solution, k, derivative, tol)
    k0 = 2.0 * math.pi / solution.L
    # finufft's modes run from -(M // 2) to (M - 1) // 2 along each axis: the kept modes m_lo ..
    # m_hi and 0 .. n_hi are those shifted by (sx, sy), a phase factor at each point.
    sx, sy = m_lo + block.shape[0] // 2, block.shape[1] // 2
    X, Y = np.mod(k0 * x.ravel(), 2.0 * math.pi), np.mod(k0 * y.ravel(), 2.0 * math.pi)
    sums = finufft.nufft2d2(X, Y, np.ascontiguousarray(block), isign=1, eps=NUFFT_TOLERANCE, nthreads=1)
    return (sums * np.exp(1j * (sx * X + sy * Y))).real.reshape(x.shape)


def evaluate_exactly(solution, k, x, y, derivative=(0, 0), tol=EVAL_TOL):
    """``evaluate`` by the direct sum: products of complex-exponential matrices, (E_x @ C) * E_y,
    in chunks of points (the check of the NUFFT, and its definition)."""
    x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    block, m_lo = _kept(solution, k, derivative, tol)
    k0 = 2.0 * math.pi / solution.L
    m = np.arange(m_lo, m_lo + block.shape[0])
    n = np.arange(block.shape[1])
    xs, ys = x.ravel(), y.ravel()
    values = np.empty(xs.size)
    chunk = max(1, CHUNK_VALUES // max(m.size, n.size))
    for start in range(0, xs.size, chunk):
        part = slice(start, start + chunk)
        Ex = np.exp(1j * k0 * np.outer(xs[part], m))
        Ey = np.exp(1j * k0 * np.outer(ys[part], n))
        values[part] = np.einsum("pn,pn->p", Ex @ block, Ey).real
    return values.reshape(x.shape)


def _kept(solution, k, derivative, tol):
    """(block, m_lo): the weighted terms ``truncation`` keeps, block[a, b] the mode (m_lo + a, b)."""
    W = _weighted(solution, k, derivative)
    m_lo, m_hi, n_hi, _ = _box(W, tol)
    return W[np.arange(m_lo, m_hi + 1) % solution.N, :n_hi + 1], m_lo


def full_coefficients(C):
    """The full N x N coefficient array (fft order in both axes) of the rfft2-layout C."""
    N = C.shape[0]
    h = N // 2
    full = np.zeros((N, N), dtype=complex)
    full[:, :h + 1] = C
    negative = (-np.arange(N)) % N  # the row of -m
    full[:, h + 1:] = C[negative][:, h - 1:0:-1].conj()  # column N - q is n = -q, q = h-1..1
    return full


def grid_values(solution, k, n):
    """T at output k on the n x n nodes (i L/n, j L/n), array [i, j] (x index, y index): exact,
    by an inverse FFT of the coefficients folded onto n modes (m mod n: the nodes see no more),
    which for n == N is the inverse FFT of the coefficients themselves."""
    full = full_coefficients(solution.coefficients[k])
    m = np.fft.fftfreq(solution.N, 1.0 / solution.N).astype(np.int64) % n
    folded = np.zeros((n, solution.N), dtype=complex)
    np.add.at(folded, m, full)
    grid = np.zeros((n, n), dtype=complex)
    np.add.at(grid.T, m, folded.T)
    return np.fft.ifft2(grid).real * n * n


def spectral_tail(solution, k):
    """Sum of |coefficients| (both half-planes) of the modes beyond N/4 in m or n at output k: the
    most the N/2 truncation of this same field differs from it at any point (units of A)."""
    m, n = mode_numbers(solution.N)
    outer = (np.abs(m)[:, None] > solution.N // 4) | (n[None, :] > solution.N // 4)
    return float(np.sum(np.abs(_weighted(solution, k, (0, 0)))[outer]))


def converged_error(solution, x, y):
    """Estimates of the reference's error at the points (x, y) (cm), one (space, time) pair per
    output time (units of A): space = max |T_N - T_{N/2}| at the same dt, time = max |T_dt -
    T_{2 dt}| at the same N (|T_dt - T_{dt/2}| when 2 dt does not divide the output times, as a
    dt not from ``step_rule`` may not). Each but the last is the error of the coarser solution,
    so it bounds the reference's own error once the resolution converges (faster than
    geometrically in N; by 16 per halving of dt for RK4). Costs three quarters of the
    reference's solve (one and a quarter with dt/2)."""
    s = solution
    args = (s.L, s.U0, s.alpha, s.sigma0, s.c0x, s.c0y)
    half = solve(*args, s.N // 2, s.times, s.dt)
    double = solve(*args, s.N, s.times, 2.0 * s.dt if _divides(2.0 * s.dt, s.times) else 0.5 * s.dt)
    errors = []
    for k in range(s.times.size):
        T = evaluate(s, k, x, y)
        errors.append((float(np.max(np.abs(T - evaluate(half, k, x, y)))),
                       float(np.max(np.abs(T - evaluate(double, k, x, y))))))
    return errors


