"""Exact solution for heat carried by plane Couette flow (units: cm, s, T in units of A).

Scene: u = (gamma (y - H/2), 0) between plates y = 0 and y = H (held at T = 0), periodic in x
on [0, Lx).  PDE: T_t + u T_x = alpha (T_xx + T_yy).  Initial T = A exp(-|x - c0|^2 / (2 sigma0^2)).

Unbounded problem (no walls): with r = (x, y - H/2) the flow is u = B r, B = [[0, gamma], [0, 0]].
A Gaussian stays Gaussian: its centre m moves with dm/dt = B m and its covariance S obeys
dS/dt = B S + S B^T + 2 alpha I, S(0) = sigma0^2 I.  Written out,
    dSyy/dt = 2 alpha,  dSxy/dt = gamma Syy,  dSxx/dt = 2 gamma Sxy + 2 alpha,
whence
    Syy = sigma0^2 + 2 alpha t
    Sxy = sigma0^2 gamma t + alpha gamma t^2
    Sxx = sigma0^2 (1 + gamma^2 t^2) + 2 alpha (t + gamma^2 t^3 / 3)
(for alpha = 0 this is exp(Bt) S0 exp(B^T t), the sheared blob).  The integral of T is conserved
(div u = 0), so the amplitude is amp = A sqrt(det S0 / det S(t)) = A sigma0^2 / sqrt(det S) and
    T = amp exp(-d^T S^-1 d / 2),  d = (x - cx(t), y - cy).
The x-periodic solution is the sum over images x + k Lx (each image solves the PDE, since u does
not depend on x).

Walls: the unbounded solution ignores T = 0 on y = 0, H.  The difference between the walled and
the unbounded solutions solves the same PDE with zero initial data and the unbounded solution's
(negated) wall values as boundary data, so by the maximum principle it is bounded by the largest
wall value of the unbounded solution up to time t: ``wall_term``; the scene refuses a case
whose wall term exceeds a tolerance.

numpy only; no imports from the package.
"""
import math

import numpy as np

# Relative size (to A) below which the neglected images' sum is kept.
IMAGE_TOL = 1e-16


def peclet(gamma, sigma0, alpha):
    """Pe = gamma sigma0^2 / alpha (gamma in s^-1, sigma0 in cm, alpha in cm2 s^-1)."""
    return gamma * sigma0**2 / alpha


def covariance(t, gamma, alpha, sigma0):
    """Covariance (cm^2) of the sheared, diffusing Gaussian at time t (s), solution of
    dS/dt = B S + S B^T + 2 alpha I, B = [[0, gamma], [0, 0]], S(0) = sigma0^2 I:
    Sxx = sigma0^2 (1 + gamma^2 t^2) + 2 alpha (t + gamma^2 t^3 / 3),
    Sxy = sigma0^2 gamma t + alpha gamma t^2,  Syy = sigma0^2 + 2 alpha t.
    Returns (Sxx, Sxy, Syy), broadcast over the arguments."""
    t = np.asarray(t, dtype=float)
    s2 = sigma0**2
    sxx = s2 * (1.0 + gamma**2 * t**2) + 2.0 * alpha * (t + gamma**2 * t**3 / 3.0)
    sxy = s2 * gamma * t + alpha * gamma * t**2
    syy = s2 + 2.0 * alpha * t
    return sxx, sxy, syy


def centre(t, gamma, c0x, c0y, H):
    """Centre (cm) at time t (s): (c0x + gamma (c0y - H/2) t, c0y).
    cx is NOT wrapped into [0, Lx); ``temperature`` does the wrapping."""
    t = np.asarray(t, dtype=float)
    cx = c0x + gamma * (c0y - H / 2.0) * t
    return cx, np.broadcast_to(np.asarray(c0y, dtype=float), np.shape(cx)) + 0.0


def _tail_bound(K, sxx, Lx):
    """Upper bound (relative to A) of the images |k| > K at a point with |x - cx| <= Lx/2.

    Image k at such a point is at x-distance >= (|k| - 1/2) Lx, and for a fixed x-distance dx
    the Gaussian's largest value over y is amp exp(-dx^2 / (2 Sxx)) <= A exp(-dx^2 / (2 Sxx)).
    With a = (K + 1/2) Lx, s = sqrt(Sxx), both sides and the sum bounded by an integral
    (Mills' ratio for the Gaussian tail):
        tail <= 2 exp(-a^2 / (2 s^2)) (1 + s^2 / (a Lx)).
    """
    a = (K + 0.5) * Lx
    return 2.0 * math.exp(-a * a / (2.0 * sxx)) * (1.0 + sxx / (a * Lx))


def image_count(t, gamma, alpha, sigma0, Lx, tol=IMAGE_TOL):
    """Number K of images each side (k = -K..K, after wrapping x - cx into [-Lx/2, Lx/2)).

    Rule: the smallest K >= 1 with 2 exp(-a^2 / (2 Sxx)) (1 + Sxx / (a Lx)) <= tol,
    a = (K + 1/2) Lx, Sxx = Sxx(max t): the neglected images sum to less than tol * A
    everywhere (see ``_tail_bound``).  Roughly K = ceil(8.6 sqrt(Sxx) / Lx - 1/2): K = 1 for the
    scene's defaults up to strain ~ 6."""
    sxx = float(np.max(covariance(np.max(np.asarray(t, dtype=float)), gamma, alpha, sigma0)[0]))
    z = math.sqrt(2.0 * math.log(2.0 / tol))
    K = max(1, int(math.ceil(z * math.sqrt(sxx) / Lx - 0.5)))
    while _tail_bound(K, sxx, Lx) > tol:
        K += 1
    return K


def temperature(x, y, t, gamma, alpha, sigma0, A, c0x, c0y, Lx, H, n_images=None):
    """Exact x-periodic temperature of the unbounded (no walls) problem at (x, y) cm, t s:
    T = sum_k amp exp(-d_k^T S^-1 d_k / 2), d_k = (x - cx + k Lx, y - cy), k = -K..K,
    amp = A sigma0^2 / sqrt(det S), S = covariance(t), (cx, cy) = centre(t), x - cx wrapped
    into [-Lx/2, Lx/2) first.  K = image_count(max t) unless n_images is given (n_images = 0: the
    single Gaussian nearest in x, no images).  Broadcasts over x, y, t."""
    x, y, t = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (x, y, t)))
    K = image_count(t, gamma, alpha, sigma0, Lx) if n_images is None else int(n_images)
    sxx, sxy, syy = covariance(t, gamma, alpha, sigma0)
    cx, cy = centre(t, gamma, c0x, c0y, H)
    det = sxx * syy - sxy**2
    # S^-1 = [[syy, -sxy], [-sxy, sxx]] / det
    ixx, ixy, iyy = syy / det, -sxy / det, sxx / det
    amp = A * sigma0**2 / np.sqrt(det)
    dx0 = np.mod(x - cx + Lx / 2.0, Lx) - Lx / 2.0
    dy = y - cy
    total = np.zeros(x.shape)
    for k in range(-K, K + 1):
        dx = dx0 + k * Lx
        total += np.exp(-0.5 * (ixx * dx * dx + 2.0 * ixy * dx * dy + iyy * dy * dy))
    return amp * total


def determinant(t, gamma, alpha, sigma0):
    """det S (cm^4) of ``covariance`` at time t (s), summed without cancellation:
    det = Syy^2 + alpha gamma^2 t^3 (2 sigma0^2 + alpha t) / 3 (Sxx Syy - Sxy^2 multiplied out; the
    difference loses the digits of the strain squared, all of them when alpha is small)."""
    t = np.asarray(t, dtype=float)
    syy = sigma0**2 + 2.0 * alpha * t
    return syy * syy + alpha * gamma**2 * t**3 * (2.0 * sigma0**2 + alpha * t) / 3.0


# Terms of ``_theta``'s sums each side of k = 0: the first one left out is below
# exp(-pi (THETA_TERMS + 1)^2) ~ 1e-49 of the k = 0 term.
THETA_TERMS = 5


def _theta(c):
    """sum over all integers k of exp(-c k^2), c > 0 (array): the direct sum where c >= pi, else
    Jacobi's imaginary transformation (Poisson summation) sqrt(pi / c) sum_m exp(-pi^2 m^2 / c),
    whose terms fall as fast where the direct ones fall slowly; THETA_TERMS terms each side."""
    c = np.asarray(c, dtype=float)
    k2 = np.arange(1, THETA_TERMS + 1)[:, None] ** 2.0
    wide = c < math.pi
    rate = np.where(wide, math.pi**2 / c, c).reshape(-1)
    sums = 1.0 + 2.0 * np.exp(-rate * k2).sum(axis=0)
    return np.where(wide, np.sqrt(math.pi / c), 1.0) * sums.reshape(c.shape)


def _wall_value(s, gamma, alpha, sigma0, c0y, Lx, H):
    """Largest value over x on either wall at times s (s, array), relative to A (exact).

    On the line y = yw (dy = yw - cy) the quadratic form is
    Ixx (dx - x*)^2 + dy^2 / Syy, with Ixx = Syy / det, so the wall profile is
    amp exp(-dy^2 / (2 Syy)) sum_k exp(-(dx - x* + k Lx)^2 Ixx / 2); that periodic sum of equal
    Gaussians (a theta function, positive Fourier coefficients) peaks at dx = x*, where it is
    sum_k exp(-k^2 Lx^2 Ixx / 2) (``_theta``: a few terms, however many images overlap)."""
    syy = covariance(s, gamma, alpha, sigma0)[2]
    det = determinant(s, gamma, alpha, sigma0)
    amp = sigma0**2 / np.sqrt(det)
    theta = _theta(0.5 * Lx * Lx * syy / det)
    dy = min(c0y, H - c0y)  # nearer wall: cy = c0y is fixed, the form decreases with |dy|
    return amp * np.exp(-0.5 * dy * dy / syy) * theta


def wall_term(t, gamma, alpha, sigma0, c0y, Lx, H, n_grid=2048):
    """max over 0 <= s <= t of the unbounded solution's largest value on the walls y = 0, H,
    relative to A: an upper bound of |T_walled - T_unbounded| / A up to t (maximum principle).

    The value at time s is exact (``_wall_value``: a few terms at any strain, all times of the
    grid at once, so planning does not grow with the images that overlap); the maximum over s is
    taken on a grid of n_grid + 1 times and refined by golden-section search in the grid cell pair
    around the grid maximum.  Scalar t (s); c0y, Lx, H in cm.  Note: the wall values need not be
    monotone in s (without shear they peak when Syy = dy^2 / 2)."""
    t = float(t)
    if t < 0:
        raise ValueError(f"wall_term needs t >= 0, got t = {t!r} s")
    f = lambda s: float(_wall_value(s, gamma, alpha, sigma0, c0y, Lx, H))  # noqa: E731
    if t == 0.0:
        return f(0.0)
    s = np.linspace(0.0, t, n_grid + 1)
    v = _wall_value(s, gamma, alpha, sigma0, c0y, Lx, H)
    j = int(np.argmax(v))
    lo, hi = s[max(j - 1, 0)], s[min(j + 1, n_grid)]
    best = v[j]
    r = (math.sqrt(5.0) - 1.0) / 2.0
    a, b = lo, hi
    c, d = b - r * (b - a), a + r * (b - a)
    fc, fd = f(c), f(d)
    for _ in range(60):
        if fc > fd:
            b, d, fd = d, c, fc
            c = b - r * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + r * (b - a)
            fd = f(d)
    return max(best, fc, fd)
