"""Analytical series for the plate: every edge at Tb, initial Ti (SPEC "Scene plate").

T = Tb + (Ti - Tb) * P(x, L, t) * P(y, H, t), where P is the 1-D odd-sine series
P(x, L, t) = (4 / pi) * sum_{k odd} exp(-alpha pi^2 k^2 t / L^2) sin(k pi x / L) / k.
Each series is summed until the first omitted term is below round-off of the leading one, so
the number of terms adapts to t (a few at t >= 1 s, thousands near t = 0).

Below them, the same for the other scenes: the convective plate (``convective_plate_temperature``,
a product of 1-D Robin series) and the disk (``disk_temperature``, a Fourier-Bessel series).
scipy is imported only inside the functions that need it, so importing this module stays cheap.
"""
import numpy as np

# Relative size of the first omitted term; below double-precision round-off.
_TAIL = 1e-17
# Above this many terms (t of order 1e-9 L^2 / alpha) the series is refused rather than truncated.
_MAX_TERMS = 2_000_000


def terms_needed(length, alpha, t):
    """Number of odd terms k = 1, 3, ... whose tail exp(-a k^2 t) / k is below round-off."""
    a = alpha * np.pi**2 / length**2
    # Smallest odd k with exp(-a k^2 t) / k < _TAIL; exp(-a k^2 t) < _TAIL suffices.
    k = np.sqrt(-np.log(_TAIL) / (a * t))
    count = int(np.ceil((k + 1.0) / 2.0)) + 1
    if count > _MAX_TERMS:
        raise ValueError(
            f"t = {t!r} s is too close to 0 for the series to converge within {_MAX_TERMS} terms "
            f"(L = {length!r} cm, alpha = {alpha!r} cm2 s-1); use t > {1e-3 * length**2 / alpha:g} s"
        )
    return count


def shortest_time(length, alpha):
    """The smallest t (s) at which ``terms_needed`` sums the series within _MAX_TERMS terms."""
    return -np.log(_TAIL) / (alpha * np.pi**2 / length**2 * (2.0 * _MAX_TERMS - 3.0) ** 2)


def odd_sine_series(x, length, alpha, t):
    """P(x, L, t) = (4/pi) sum_{k odd} exp(-alpha pi^2 k^2 t / L^2) sin(k pi x / L) / k.

    P -> 1 inside (0, L) as t -> 0 and is 0 at x = 0 and x = L. At t = 0 the initial value
    (1 inside, 0 on the edges) is returned, since the series there is only conditionally convergent.
    """
    x = np.asarray(x, dtype=float)
    if t < 0:
        raise ValueError(f"t = {t!r} s: the analytical solution needs t >= 0")
    if t == 0:
        return np.where((x > 0) & (x < length), 1.0, 0.0)
    k = 2.0 * np.arange(terms_needed(length, alpha, t)) + 1.0
    result = np.zeros(x.shape)
    chunk = max(1, 4_000_000 // max(x.size, 1))  # bound memory for many terms times many points
    for start in range(0, k.size, chunk):
        kk = k[start:start + chunk]
        decay = np.exp(-alpha * np.pi**2 * kk**2 * t / length**2) / kk
        result += np.tensordot(decay, np.sin(np.multiply.outer(kk, np.pi * x / length)), axes=1)
    return 4.0 / np.pi * result


def plate_temperature(x, y, t, L, H, alpha, Ti, Tb):
    """Exact T (degree_Celsius) at the points (x, y) (cm, arrays of one shape) at time t (s)."""
    return Tb + (Ti - Tb) * odd_sine_series(x, L, alpha, t) * odd_sine_series(y, H, alpha, t)


# ---------------------------------------------------------------------------------------------
# Scene "convective plate" (Rook, Yildiz & Dost 2007, Problem 2): edges x = 0 and y = 0
# insulated, edges x = L and y = H convective, -k dT/dn = hc (T - T_inf), initial Ti.
# (T - T_inf) / (Ti - T_inf) = X(x, t) * Y(y, t), each a 1-D Robin series:
# X(x, t) = sum_n C_n cos(beta_n x / L) exp(-beta_n^2 alpha t / L^2), beta_n tan beta_n = Bi,
# Bi = hc L / k, C_n = 4 sin beta_n / (2 beta_n + sin 2 beta_n).
# Term count: beta_0 < pi/2, beta_n >= n pi and |C_n| < 1 <= C_0 for n >= 1, so the first
# omitted term is below _TAIL times the leading one once exp(-(beta_n^2 - beta_0^2) a t) < _TAIL.
# ---------------------------------------------------------------------------------------------

def robin_roots(biot, count):
    """The first ``count`` positive roots of beta tan beta = Bi (Bi > 0), to round-off.

    Root n lies in (n pi, n pi + pi/2), where it is the only zero of the increasing, pole-free
    g(u) = (n pi + u) sin u - Bi cos u, u = beta - n pi; each is found by Newton's method on u,
    safeguarded by bisection of that bracket, all n at once. Working in u keeps the argument of
    sin and cos in (0, pi/2), so no large-argument reduction spoils the root.
    """
    biot = float(biot)
    if not biot > 0 or not np.isfinite(biot):
        raise ValueError(f"Bi = {biot!r}: the Robin roots need a finite Bi > 0")
    npi = np.pi * np.arange(int(count), dtype=float)
    lo, hi = np.zeros_like(npi), np.full_like(npi, np.pi / 2)
    # arctan(Bi / beta) with beta ~ n pi + pi/4, and ~ sqrt(Bi) for the first root at small Bi.
    u = np.arctan(biot / np.maximum(npi + np.pi / 4, np.sqrt(biot)))
    eps = np.finfo(float).eps
    for _ in range(200):
        s, c = np.sin(u), np.cos(u)
        g = (npi + u) * s - biot * c
        lo = np.where(g < 0, u, lo)
        hi = np.where(g > 0, u, hi)
        new = u - g / ((1.0 + biot) * s + (npi + u) * c)
        new = np.where((new > lo) & (new < hi), new, 0.5 * (lo + hi))
        done = (np.abs(new - u) <= 2.0 * eps * (npi + new)) | (g == 0)
        u = np.where(g == 0, u, new)
        if done.all():
            return npi + u
    raise RuntimeError(f"robin_roots did not converge for Bi = {biot!r}")  # pragma: no cover


def robin_terms_needed(length, alpha, t):
    """Number of Robin terms n = 0, 1, ... whose first omitted term is below round-off of the first.

    Independent of Bi: it bounds beta_n >= n pi and beta_0 < pi / 2.
    """
    m = np.sqrt(-np.log(_TAIL) * length**2 / (alpha * t * np.pi**2) + 0.25)
    count = int(np.floor(m)) + 1
    if count > _MAX_TERMS:
        raise ValueError(
            f"t = {t!r} s is too close to 0 for the series to converge within {_MAX_TERMS} terms "
            f"(L = {length!r} cm, alpha = {alpha!r} cm2 s-1); use t >= "
            f"{robin_shortest_time(length, alpha):g} s"
        )
    return count


def robin_shortest_time(length, alpha):
    """The smallest t (s) at which ``robin_terms_needed`` sums the series within _MAX_TERMS terms."""
    return -np.log(_TAIL) * length**2 / (alpha * np.pi**2 * ((_MAX_TERMS - 2.0) ** 2 - 0.25))


def robin_series(x, length, alpha, t, biot):
    """X(x, L, t) = sum_n C_n cos(beta_n x / L) exp(-beta_n^2 alpha t / L^2), beta_n tan beta_n = Bi.

    The slab [0, L] insulated at x = 0, convective at x = L (Bi = hc L / k), initially 1, ambient 0.
    At t = 0 the initial value 1 is returned, since the series there converges only conditionally.
    """
    x = np.asarray(x, dtype=float)
    if t < 0:
        raise ValueError(f"t = {t!r} s: the analytical solution needs t >= 0")
    if t == 0:
        return np.ones(x.shape)
    beta = robin_roots(biot, robin_terms_needed(length, alpha, t))
    result = np.zeros(x.shape)
    chunk = max(1, 4_000_000 // max(x.size, 1))  # bound memory for many terms times many points
    for start in range(0, beta.size, chunk):
        b = beta[start:start + chunk]
        weight = 4.0 * np.sin(b) / (2.0 * b + np.sin(2.0 * b)) * np.exp(-b**2 * alpha * t / length**2)
        result += np.tensordot(weight, np.cos(np.multiply.outer(b, x / length)), axes=1)
    return result


def convective_plate_temperature(x, y, t, L, H, alpha, Ti, T_inf, k, hc):
    """Exact T (degree_Celsius) of the convective plate at the points (x, y) (cm) at time t (s).

    k in W cm-1 K-1 and hc in W cm-2 K-1 (any units whose ratio hc / k is in cm-1).
    """
    X = robin_series(x, L, alpha, t, hc * L / k)
    Y = robin_series(y, H, alpha, t, hc * H / k)
    return T_inf + (Ti - T_inf) * X * Y


# ---------------------------------------------------------------------------------------------
# The disk: radius R, initial Ti inside, the circle held at Tb.
# (T - Tb) / (Ti - Tb) = sum_n 2 / (lambda_n J1(lambda_n)) J0(lambda_n r / R) exp(-lambda_n^2 alpha t / R^2),
# lambda_n the zeros of J0. Term count: lambda_n > (n - 1/4) pi and |2 / (lambda_n J1(lambda_n))|
# falls with n, so the first omitted term is below _TAIL times the first once
# exp(-(lambda_n^2 - lambda_1^2) a t) < _TAIL.
# ---------------------------------------------------------------------------------------------

_J0_FIRST_ZERO = 2.404825557695773


def bessel_j0_zeros(count):
    """The first ``count`` zeros of J0, to round-off: McMahon's expansion, then Newton's method.

    Vectorised, so millions of zeros cost a fraction of a second (scipy's jn_zeros is slower there).
    """
    from scipy.special import j0, j1

    b = np.pi * (np.arange(1, int(count) + 1) - 0.25)
    z = b + 1.0 / (8 * b) - 124.0 / (3 * (8 * b) ** 3) + 120928.0 / (15 * (8 * b) ** 5)
    eps = np.finfo(float).eps
    for _ in range(20):
        step = j0(z) / j1(z)  # J0' = -J1
        z = z + step
        if np.all(np.abs(step) <= 4.0 * eps * z):
            return z
    raise RuntimeError("bessel_j0_zeros did not converge")  # pragma: no cover


def disk_terms_needed(radius, alpha, t):
    """Number of terms n = 1, 2, ... whose first omitted term is below round-off of the first."""
    m = 0.25 + np.sqrt(-np.log(_TAIL) * radius**2 / (alpha * t) + _J0_FIRST_ZERO**2) / np.pi
    count = int(np.floor(m))
    if count > _MAX_TERMS:
        raise ValueError(
            f"t = {t!r} s is too close to 0 for the series to converge within {_MAX_TERMS} terms "
            f"(R = {radius!r} cm, alpha = {alpha!r} cm2 s-1); use t >= "
            f"{disk_shortest_time(radius, alpha):g} s"
        )
    return count


def disk_shortest_time(R, alpha):
    """The smallest t (s) at which ``disk_terms_needed`` sums the series within _MAX_TERMS terms."""
    lam = np.pi * (_MAX_TERMS - 1.25)
    return -np.log(_TAIL) * R**2 / (alpha * (lam**2 - _J0_FIRST_ZERO**2))


def disk_temperature(x, y, t, cx, cy, R, alpha, Ti, Tb):
    """Exact T (degree_Celsius) of the disk of centre (cx, cy) and radius R (cm) at the points (x, y).

    Points with r <= R are summed (r = R gives Tb to round-off); points outside the disk get Tb.
    At t = 0 the initial value is returned: Ti for r < R, Tb for r >= R.
    """
    from scipy.special import j0, j1

    r = np.hypot(np.asarray(x, dtype=float) - cx, np.asarray(y, dtype=float) - cy)
    if t < 0:
        raise ValueError(f"t = {t!r} s: the analytical solution needs t >= 0")
    if t == 0:
        return np.where(r < R, float(Ti), float(Tb))
    lam = bessel_j0_zeros(disk_terms_needed(R, alpha, t))
    s = np.minimum(r / R, 1.0).ravel()
    result = np.zeros(s.shape)
    chunk = max(1, 4_000_000 // max(s.size, 1))  # bound memory for many terms times many points
    for start in range(0, lam.size, chunk):
        lc = lam[start:start + chunk]
        weight = 2.0 / (lc * j1(lc)) * np.exp(-lc**2 * alpha * t / R**2)
        result += np.tensordot(weight, j0(np.multiply.outer(lc, s)), axes=1)
    result = result.reshape(r.shape)
    return np.where(r > R, float(Tb), Tb + (Ti - Tb) * result)
