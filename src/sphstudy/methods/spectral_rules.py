"""The spectral reference's rules before any solve, plain arithmetic: a study's planning (the
reference's name, its cost) and the moving solver's step limits read them without the compiled
reference (``spectral``).

Resolution. ``resolution`` picks N from the thinnest filament the cells can make by t_end (pure
strain at the cells' largest rate, floored by the Batchelor scale), ``step_rule`` dt from the
advective CFL of the highest retained wave number; ``refusal`` says whether a case's reference
fits this machine (MAX_N, memory).
"""
import math
from fractions import Fraction

from ..common.workers import physical_memory

# Relative size of a filament's Fourier amplitude at the highest retained wave number: the
# resolution rule keeps k_max l >= sqrt(2 ln(1 / TAIL)) for the thinnest filament width l.
TAIL = 1e-16
# RK4's stability interval on the imaginary axis: |1 + z + ... + z^4/24| <= 1 for z = i y,
# |y| <= 2 sqrt(2).
RK4_IMAGINARY = 2.0 * math.sqrt(2.0)
# The default step's advective Courant number dt sqrt(2) U0 k_max, sqrt(2) U0 k_max bounding the
# advection operator's spectral radius (|u| <= U0, |k| <= sqrt(2) k_max): 1 leaves dt and 2 dt
# stable (``spectral.converged_error`` runs 2 dt).
CFL = 1.0
# The coarsest reference: its modes reach a few times the spot's own width at any diffusivity.
SMALLEST_N = 64
# Largest reference: N = 4096 (4096 x 2049 modes, about 0.13 GB a field) already takes hours on
# one core; 8192 would take eight times as long (twice the steps, four times the modes).
MAX_N = 4096
# Complex fields held while stepping: the state, two stage inputs and the stage sum; and while
# evaluating: the weighted copy, its magnitudes and their two running sums (``spectral._box``).
_WORK_FIELDS = 4
_EVALUATION_FIELDS = 3
# Bytes of a complex coefficient.
_BYTES_PER_MODE = 16
# Points times modes whose exponentials an evaluation (``spectral.evaluate``) holds at once (32 MB
# each of E_x, E_y).
CHUNK_VALUES = 2_000_000
# Seconds per mode per right-hand side on one core (stencil and stage update), for the estimate
# (benchmarks/spectral.py measures the solves).
_SECONDS_PER_MODE_STAGE = 6e-9


def _common_step(times):
    """The largest step (s) dividing every one of ``times`` (as exact fractions; ValueError if a
    time is not a fraction of denominator <= 10^6 to 1e-12 relative)."""
    fractions = []
    for t in times:
        f = Fraction(float(t)).limit_denominator(10**6)
        if abs(float(f) - t) > 1e-12 * max(abs(t), 1.0):
            raise ValueError(f"output time {t!r} s has no common step with the others")
        fractions.append(f)
    step = Fraction(0)
    for f in fractions:
        step = Fraction(math.gcd(step.numerator * f.denominator, f.numerator * step.denominator),
                        step.denominator * f.denominator)
    return float(step)


def advective_limit(L, U0, N):
    """Largest stable dt (s) of RK4 for the advection on N x N modes: RK4_IMAGINARY / (sqrt(2) U0
    k_max), k_max = 2 pi (N/2 - 1) / L the highest retained wave number (the advection operator is
    skew-adjoint, its eigenvalues imaginary and at most sqrt(2) U0 k_max); inf for U0 = 0 (the
    integrating factor is stable at any dt)."""
    if U0 == 0:
        return math.inf
    return RK4_IMAGINARY / (math.sqrt(2.0) * abs(U0) * 2.0 * math.pi * (N // 2 - 1) / L)


def step_rule(L, U0, N, times):
    """Default dt (s): the largest dt <= CFL / (sqrt(2) U0 k_max) (``advective_limit`` times
    CFL / RK4_IMAGINARY) such that dt and 2 dt divide every output time (an even number of steps
    per common step of the times: ``converged_error`` runs 2 dt); for U0 = 0 (diffusion, exact by
    the integrating factor) half the output times' common step."""
    common = _common_step([t for t in times if t > 0] or [1.0])
    largest = advective_limit(L, U0, N) * CFL / RK4_IMAGINARY
    return common / (2 * max(1, math.ceil(common / (2.0 * largest) * (1.0 - 1e-12))))


def filament_width(t, L, U0, alpha, sigma0):
    """Width l (cm) of the thinnest filament at t (s), a lower bound: a Gaussian of width sigma0
    in a pure strain of rate gamma = U0 k0 (the cells' largest) and diffusion, whose variance is
    l^2 = l_B^2 + (sigma0^2 - l_B^2) exp(-2 gamma t), l_B = sqrt(alpha / gamma) (Batchelor)."""
    gamma = abs(U0) * 2.0 * math.pi / L
    if gamma == 0:
        return sigma0
    batchelor = alpha / gamma
    return math.sqrt(batchelor + (sigma0**2 - batchelor) * math.exp(-2.0 * gamma * t))


def resolution(L, U0, alpha, sigma0, t_end):
    """(N, dt) of a converged reference to t_end (s): the smallest power of two N >= SMALLEST_N
    whose highest retained wave number k_max = 2 pi (N/2 - 1) / L resolves the thinnest filament
    to TAIL, k_max l(t_end) >= sqrt(2 ln(1 / TAIL)) (``filament_width``), and ``step_rule``'s
    dt for t_end alone (a solve's own output times may need a smaller one)."""
    need = math.sqrt(2.0 * math.log(1.0 / TAIL)) / filament_width(t_end, L, U0, alpha, sigma0)
    N = SMALLEST_N
    while 2.0 * math.pi * (N // 2 - 1) / L < need:
        N *= 2
    return N, step_rule(L, U0, N, [t_end])


def memory_bytes(N, n_times):
    """Memory (bytes) of a reference on N x N modes with n_times outputs and its error estimate
    (``converged_error``): the coefficients of the reference, of the 2 dt and the N/2 solves,
    the work fields, an evaluation's temporaries and its exponentials of one chunk of points."""
    fields = _WORK_FIELDS + _EVALUATION_FIELDS + 2.25 * n_times
    return int(fields * N * (N // 2 + 1) * _BYTES_PER_MODE + 3 * CHUNK_VALUES * _BYTES_PER_MODE)


def estimated_seconds(L, U0, N, t_end):
    """Rough solve time (s) on one core: four right-hand sides per step of the default dt."""
    steps = t_end / step_rule(L, U0, N, [t_end]) if t_end > 0 else 0
    return 4.0 * steps * N * (N // 2 + 1) * _SECONDS_PER_MODE_STAGE


def refusal(L, U0, alpha, sigma0, t_end, n_times, memory=None):
    """Why the reference of this case does not fit the machine (text), or None: its N from
    ``resolution`` above MAX_N, or its memory above the machine's (``memory`` bytes, default
    this machine's physical memory). For a caller's planning, before any solve."""
    N, _ = resolution(L, U0, alpha, sigma0, t_end)
    memory = physical_memory() if memory is None else memory
    if N > MAX_N:
        return (f"the spectral reference needs N = {N} modes a side to t = {t_end:g} s, over "
                f"MAX_N = {MAX_N} (about {estimated_seconds(L, U0, N, t_end) / 3600:.3g} h)")
    need = memory_bytes(N, n_times)
    if need > memory:
        return (f"the spectral reference (N = {N}) needs about {need / 1e9:.3g} GB, more than "
                f"{memory / 1e9:.3g} GB")
    return None
