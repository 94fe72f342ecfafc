"""Remedies for particles a flow disorders, called by the stepper between steps (the Laplacians never
know): remeshing onto the lattice (``remesh``) and Fickian particle shifting (``fickian_shift``).

Setting: the box [0, L)^2, periodic in x and y; n x n particles numbered p = j n + i, started on
the lattice (i dx, j dx), dx = L / n, and moved by an incompressible flow, so each keeps the volume
V = dx^2 (cm^2). T: one temperature per particle.

Remeshing (Koumoutsakos' remeshed particle methods) interpolates T onto the lattice with Monaghan's
(1985) M4' kernel, M4'(s) = 1 - 5/2 s^2 + 3/2 |s|^3 (|s| < 1), (2 - |s|)^2 (1 - |s|) / 2
(1 <= |s| < 2), tensor product in 2-D. On the lattice M4' is a partition of unity with exact
first and second moments (it reproduces quadratics: third order) and it interpolates
(M4'(0) = 1, M4'(+-1) = M4'(+-2) = 0). Three schemes (``REMESH_SCHEMES``):

* "plain": the classic scatter, T_node = sum_p V T_p W(x_node - x_p) / dx^2. Heat and first
  moments are conserved exactly (the lattice moments of W), but sum_p V W(x_node - x_p) / dx^2 = 1
  only while the particles are near a lattice: a strain that stretches the particle spacing by a
  factor a along one axis turns it into the 1-D sum sum_i M4'(x / dx - a i), which is not 1 for
  a != 1 and does not improve with n. Zeroth order on strained particles.
* "normalised": the same scatter divided by sum_p V W (Shepard): uniform fields stay uniform
  exactly, but the first moment sum_p V W (x_p - x_node) no longer vanishes, so the scheme is first
  order (error ~ |grad T| x the moment / sum V W, ~ dx) and conserves heat only to that order. A node
  that no particle reaches (a strain that stretched the spacing beyond 4 dx) gets NaN.
* "label" (the default): interpolation in the particles' label space. Particle p carries its
  label, its lattice position at the last remesh, and the particles sit on a perfect lattice in
  labels. The flow map xi -> x is interpolated there with M4' (x(xi) = sum_p x_p W(xi - xi_p)),
  inverted at each node by Newton (x(xi*) = x_node; the nodes breadth first, each started from a
  solved neighbour's xi* continued by its Jacobian), and T is interpolated at xi* with M4': a
  gather. Uniform fields stay uniform exactly (M4' is a partition of unity on the label lattice,
  and both sums use the same weights), polynomials are reproduced through second degree in labels,
  so the error is third order on particles moved by a smooth flow (second order, O(eps^2 dx^2),
  under random jitter of eps dx, which is not a smooth map), at any strain the lattice of labels
  resolves. Heat and first moments are not conserved exactly, only to the interpolation error
  (heat to third order or better: the lattice sum of a smooth periodic function is spectrally
  accurate). For particles translated rigidly it is the plain scatter to round-off (both are
  then M4' interpolation at x_node - shift), and on the lattice it is the identity. It needs the
  particles in their lattice numbering (the caller restarts particle p at node p after each
  remesh, which keeps it) and a map the lattice resolves: Newton failing at a node raises
  ``ValueError``.

Trade-off: "plain" conserves exactly and is wrong (O(1)) once the flow has strained the particles;
"label" and "normalised" keep uniform fields uniform and conserve only to their order; "label" is
third order and reaches every node. The default is "label": a remesh is for accuracy, and the
conservation it gives up is bounded by the same third-order error.

Fickian particle shifting (Lind, Xu, Stansby & Rogers 2012, J. Comput. Phys. 231, eqs. 21-24;
PySPH's ``FickianShift`` and ``CorrectVelocities``): particle i moves by dr_i = -D grad C_i, with
C_i = sum_j V W_ij the particle concentration and grad C_i = sum_j V grad_i W_ij, down the
concentration gradient, towards uniform spacing; optionally |dr_i| <= limit dx. D = coefficient
h^2 (cm^2), coefficient 0.25 by default (the h^2 form of D that King & Lind 2021, J. Non-Newton.
Fluid Mech., use for Taylor-Green vortices; PySPH's D = A h |u| dt, A from Skillen et al. 2013,
needs a velocity and a time step, which a between-steps remedy has not). Stability, in the
continuum: a shift multiplies a density wave of wavenumber k by 1 - D k^2 What(k), What the kernel's
2-D Fourier transform; at coefficient 0.25, D k^2 What peaks at 0.55 for the cubic spline (0.64
Wendland C2, 0.37 quintic), so no wave overshoots (the cubic spline's would from a coefficient of
0.45 on, and grow from 0.9). The temperature is carried by the Taylor term T_i += dr_i . grad T_i
with the renormalised gradient grad T_i = B_i^-1 sum_j V (T_j - T_i) grad_i W_ij,
B_i = sum_j V (x_j - x_i) (x) grad_i W_ij (exact on linear fields wherever B_i is invertible).
The tensile correction of Lind et al. (their eq. 23) is not applied: it serves free surfaces.
"""
import math

import numpy as np
from numba import njit

from ..common import jit_cache  # noqa: F401  (first: sets numba's cache folder before any @njit)
from ..sph.compiled_kernels import kernel_norm, slope_of
from ..sph.kernels import SUPPORT_FACTORS
from .flows import nearest_image, pair_offset, wrapped

PLAIN, NORMALISED, LABEL = 0, 1, 2
REMESH_SCHEMES = {"plain": PLAIN, "normalised": NORMALISED, "label": LABEL}
DEFAULT_SHIFT_COEFFICIENT = 0.25  # D / h^2
NEWTON_TOLERANCE = 1e-4  # the Newton step (spacings) that ends a label inversion: error ~ its square
NEWTON_ITERATIONS = 50
RANK_RATIO = 1e-8  # B_i's eigenvalue ratio below which its smaller direction counts as unresolved


# ------------------------------------------------------------------------------------------- M4'
@njit(cache=True, inline="always")
def m4(s):
    """Monaghan's M4'(s) (dimensionless), 1-D."""
    s = abs(s)
    if s < 1.0:
        return 1.0 - 2.5 * s * s + 1.5 * s * s * s
    if s < 2.0:
        return 0.5 * (2.0 - s) * (2.0 - s) * (1.0 - s)
    return 0.0


@njit(cache=True, inline="always")
def _m4_stencil(s, w, dw):
    """M4' weights w[k] = M4'(s + 1 - k) of the four nodes k = 0..3 at offsets -1, 0, 1, 2 from the
    node left of a point a fraction s (0 <= s < 1) of a spacing past it, and dw = dw / ds."""
    u = s + 1.0  # outer branch: (2 - u)^2 (1 - u) / 2, derivative -(2 - u)(2 - 1.5 u)
    w[0] = 0.5 * (2.0 - u) * (2.0 - u) * (1.0 - u)
    dw[0] = -(2.0 - u) * (2.0 - 1.5 * u)
    w[1] = 1.0 - 2.5 * s * s + 1.5 * s * s * s  # inner branch, derivative -5 s + 4.5 s^2
    dw[1] = -5.0 * s + 4.5 * s * s
    v = 1.0 - s
    w[2] = 1.0 - 2.5 * v * v + 1.5 * v * v * v
    dw[2] = 5.0 * v - 4.5 * v * v
    u = 2.0 - s
    w[3] = 0.5 * (2.0 - u) * (2.0 - u) * (1.0 - u)
    dw[3] = (2.0 - u) * (2.0 - 1.5 * u)


@njit(cache=True, inline="always")
def _periodic(k, n):
    """k wrapped into [0, n): comparisons, and a division (tens of cycles for a run-time n) only
    when k is more than a period out."""
    if k < 0:
        k += n
    elif k >= n:
        k -= n
    if 0 <= k < n:
        return k
    return k % n


@njit(cache=True, inline="always")
def _four(first, n, index):
    """index = first .. first + 3 wrapped into [0, n)."""
    for k in range(4):
        index[k] = _periodic(first + k, n)


# ------------------------------------------------------------------------------------ remeshing
@njit(cache=True)
def _scatter(x, y, T, L, n, normalised, out):
    """out (n * n) = the M4' scatter of the particles' T onto the lattice, sum_p (V / dx^2) T_p W
    = sum_p T_p W per node (V = dx^2), or that divided by sum_p W (``normalised``; NaN at nodes no
    particle reaches)."""
    dx = L / n
    heat = np.zeros(n * n)
    weight = np.zeros(n * n)
    wx = np.empty(4)
    wy = np.empty(4)
    dwx = np.empty(4)
    dwy = np.empty(4)
    column = np.empty(4, np.int64)
    row = np.empty(4, np.int64)
    for p in range(x.size):
        a = x[p] / dx
        b = y[p] / dx
        i0 = int(math.floor(a))
        j0 = int(math.floor(b))
        _m4_stencil(a - i0, wx, dwx)
        _m4_stencil(b - j0, wy, dwy)
        _four(i0 - 1, n, column)
        _four(j0 - 1, n, row)
        for jj in range(4):
            for ii in range(4):
                node = row[jj] * n + column[ii]
                w = wx[ii] * wy[jj]
                heat[node] += w * T[p]
                weight[node] += w
    for q in range(n * n):
        if normalised:
            out[q] = heat[q] / weight[q] if weight[q] > 0.0 else np.nan
        else:
            out[q] = heat[q]
    return out


@njit(cache=True, inline="always")
def _invert(x, y, L, n, xn, yn, a, b, wx, wy, dwx, dwy, column, row):
    """Newton from the label (a, b) (in spacings) for x(a, b) = (xn, yn) on the M4' map of the
    particles (x, y) in lattice numbering. Returns (converged, a, b, J), J = d x / d (a, b) (cm per
    spacing: jxa, jxb, jya, jyb) at the last evaluation; on return wx, wy hold the M4' weights of
    the final (a, b) and column, row the label columns and rows of its stencil."""
    step_a = step_b = 0.0
    jxa = jxb = jya = jyb = 0.0
    previous = np.inf
    for _ in range(NEWTON_ITERATIONS):
        i0 = int(math.floor(a))
        j0 = int(math.floor(b))
        _m4_stencil(a - i0, wx, dwx)
        _m4_stencil(b - j0, wy, dwy)
        _four(i0 - 1, n, column)
        _four(j0 - 1, n, row)
        fx = fy = 0.0  # x(a, b) - x_node, by offsets from the node (the weights sum to 1)
        jxa = jxb = jya = jyb = 0.0
        for jj in range(4):  # tensor product: sums along each row of the stencil first
            sx = sxa = sy = sya = 0.0
            for ii in range(4):
                p = row[jj] * n + column[ii]
                ox = nearest_image(x[p] - xn, L)
                oy = nearest_image(y[p] - yn, L)
                sx += wx[ii] * ox
                sxa += dwx[ii] * ox
                sy += wx[ii] * oy
                sya += dwx[ii] * oy
            fx += wy[jj] * sx
            fy += wy[jj] * sy
            jxa += wy[jj] * sxa
            jya += wy[jj] * sya
            jxb += dwy[jj] * sx
            jyb += dwy[jj] * sy
        size = math.sqrt(fx * fx + fy * fy)
        if size > previous and abs(step_a) + abs(step_b) > NEWTON_TOLERANCE:
            # Newton overshot (far from the root, or past a kink of the C1 map): back off.
            step_a *= 0.5
            step_b *= 0.5
            a -= step_a
            b -= step_b
            continue
        previous = size
        det = jxa * jyb - jxb * jya
        if det == 0.0:
            break
        step_a = -(jyb * fx - jxb * fy) / det
        step_b = -(jxa * fy - jya * fx) / det
        a += step_a
        b += step_b
        if abs(step_a) + abs(step_b) <= NEWTON_TOLERANCE:  # converging quadratically
            i0 = int(math.floor(a))
            j0 = int(math.floor(b))
            _m4_stencil(a - i0, wx, dwx)
            _m4_stencil(b - j0, wy, dwy)
            _four(i0 - 1, n, column)
            _four(j0 - 1, n, row)
            return True, a, b, jxa, jxb, jya, jyb
    return False, a, b, jxa, jxb, jya, jyb


@njit(cache=True)
def _label_gather(x, y, T, L, n, out):
    """out (n * n) = T interpolated in label space at each node's label (module docstring); x, y, T
    in the lattice numbering p = j n + i. The nodes are solved breadth first from one node, each
    from a solved neighbour's label continued by its Jacobian (two Newton steps or so), or else from
    the label of the particle nearest to it among those that round to it. Returns the number of
    nodes where Newton did not converge (their out is NaN)."""
    dx = L / n
    nn = n * n
    seed_a = np.empty(nn)
    seed_b = np.empty(nn)
    nearest = np.full(nn, np.inf)
    for label_j in range(n):  # each node's nearest particle among those that round to it
        for label_i in range(n):
            p = label_j * n + label_i
            ci = int(math.floor(x[p] / dx + 0.5))
            cj = int(math.floor(y[p] / dx + 0.5))
            ex = x[p] - ci * dx
            ey = y[p] - cj * dx
            node = _periodic(cj, n) * n + _periodic(ci, n)
            d2 = ex * ex + ey * ey
            if d2 < nearest[node]:
                nearest[node] = d2
                seed_a[node] = label_i
                seed_b[node] = label_j
    start_a = np.empty(nn)
    start_b = np.empty(nn)
    queue = np.empty(nn, np.int64)
    queued = np.zeros(nn, np.bool_)
    first = int(np.argmin(nearest))
    queue[0] = first
    queued[first] = True
    start_a[first] = seed_a[first]
    start_b[first] = seed_b[first]
    tail = 1
    wx = np.empty(4)
    wy = np.empty(4)
    dwx = np.empty(4)
    dwy = np.empty(4)
    column = np.empty(4, np.int64)
    row = np.empty(4, np.int64)
    failed = 0
    head = 0
    while head < tail:
        q = queue[head]
        head += 1
        cj = q // n
        ci = q - cj * n
        xn = ci * dx
        yn = cj * dx
        ok, a, b, jxa, jxb, jya, jyb = _invert(x, y, L, n, xn, yn, start_a[q], start_b[q], wx, wy,
                                               dwx, dwy, column, row)
        if not ok and nearest[q] < np.inf:
            ok, a, b, jxa, jxb, jya, jyb = _invert(x, y, L, n, xn, yn, seed_a[q], seed_b[q], wx, wy,
                                                   dwx, dwy, column, row)
        if ok:
            value = 0.0
            for jj in range(4):
                part = 0.0
                for ii in range(4):
                    part += wx[ii] * T[row[jj] * n + column[ii]]
                value += wy[jj] * part
            out[q] = value
        else:
            out[q] = np.nan
            failed += 1
        det = jxa * jyb - jxb * jya
        for k in range(4):  # the unqueued neighbours, at node offsets (sx, sy) dx
            sx = (-1, 1, 0, 0)[k]
            sy = (0, 0, -1, 1)[k]
            other = _periodic(cj + sy, n) * n + _periodic(ci + sx, n)
            if queued[other]:
                continue
            queued[other] = True
            queue[tail] = other
            tail += 1
            if ok:  # label + J^-1 (sx, sy) dx
                start_a[other] = a + dx * (jyb * sx - jxb * sy) / det
                start_b[other] = b + dx * (jxa * sy - jya * sx) / det
            elif nearest[other] < np.inf:
                start_a[other] = seed_a[other]
                start_b[other] = seed_b[other]
            else:
                start_a[other] = a
                start_b[other] = b
    return failed


def remesh(x, y, T, L, n, scheme="label"):
    """T on the n x n lattice (node (i dx, j dx) at entry j n + i, dx = L / n) from particles at
    (x, y) (cm, in [0, L)) carrying T, by the M4' ``scheme`` ("label", "plain" or "normalised";
    the module docstring says what each conserves and keeps). For "label" the particles must be
    numbered like the lattice they started from (p = j n + i). Returns a new array; the caller
    restarts the particles on the lattice. Raises ``ValueError`` where "label" cannot invert the
    map (particles too disordered for the lattice to resolve)."""
    flag = REMESH_SCHEMES[scheme]
    x, y, T = (np.ascontiguousarray(v, float) for v in (x, y, T))
    out = np.empty(n * n)
    if flag == LABEL:
        if x.size != n * n:
            raise ValueError(f"{x.size} particles: label remeshing needs the n^2 = {n * n} of the lattice")
        failed = _label_gather(x, y, T, float(L), int(n), out)
        if failed:
            raise ValueError(f"the label map could not be inverted at {failed} of {n * n} nodes")
        return out
    return _scatter(x, y, T, float(L), int(n), flag == NORMALISED, out)


# ------------------------------------------------------------------------------------- shifting
# The per-particle pair sums of the shift, one row of 8 (a cache line) per particle: grad C_i
# (cm^-1), B_i (xx, xy, yy; dimensionless), and raw_i = sum_j V (T_j - T_i) grad_i W_ij (K / cm),
# so that grad T_i = B_i^-1 raw_i; column 7 pads the row.
GRAD_C, B_XX, B_XY, B_YY, RAW = 0, 2, 3, 4, 5
SUM_COLUMNS = 8


@njit(cache=True, inline="always")
def _add(sums, i, cx, cy, bxx, bxy, byy, rx, ry):
    """Adds one particle's pair terms into its row of ``sums``."""
    row = sums[i]
    row[GRAD_C] += cx
    row[GRAD_C + 1] += cy
    row[B_XX] += bxx
    row[B_XY] += bxy
    row[B_YY] += byy
    row[RAW] += rx
    row[RAW + 1] += ry


@njit(cache=True)
def _pair_sums(x, y, T, pi, pj, kernel, h, volume, L, sums):
    """sums (N, SUM_COLUMNS), overwritten: grad C_i = sum_j V grad_i W_ij, B_i = sum_j V (-W'/r) d d^T
    and raw_i = sum_j V (-W'/r) (T_j - T_i) d, d = x_j - x_i by the minimum image in x and y."""
    sums[:] = 0.0
    inv_h = 1.0 / h
    s2 = (SUPPORT_FACTORS[kernel] * h) ** 2
    c = volume * kernel_norm(kernel, h) * inv_h  # V W'(r) = c f'(R)
    # i's sums stay in registers while pi stays the same (lists sorted by pi), as in
    # heat.brookshaw_rhs; j's are added in place.
    current = pi[0] if pi.size else 0
    cx = cy = bxx = bxy = byy = rx = ry = 0.0
    for k in range(pi.size):
        i = pi[k]
        j = pj[k]
        if i != current:
            _add(sums, current, cx, cy, bxx, bxy, byy, rx, ry)
            current = i
            cx = cy = bxx = bxy = byy = rx = ry = 0.0
        ddx, ddy = pair_offset(x, y, i, j, L, L)
        r2 = ddx * ddx + ddy * ddy
        if 0.0 < r2 < s2:
            r = math.sqrt(r2)
            f = -c * slope_of(kernel, r * inv_h) / r  # V (-W'/r) >= 0
            # grad_i C = sum_j V W' (x_i - x_j) / r = sum_j f d; seen from j, d changes sign,
            # while d d^T and (T_j - T_i) d do not.
            fx = f * ddx
            fy = f * ddy
            pxx = fx * ddx
            pxy = fx * ddy
            pyy = fy * ddy
            dt = T[j] - T[i]
            cx += fx
            cy += fy
            bxx += pxx
            bxy += pxy
            byy += pyy
            rx += dt * fx
            ry += dt * fy
            _add(sums, j, -fx, -fy, pxx, pxy, pyy, dt * fx, dt * fy)
    if pi.size:
        _add(sums, current, cx, cy, bxx, bxy, byy, rx, ry)


@njit(cache=True, inline="always")
def _resolved(row):
    """(g_x, g_y, e_x, e_y, rank) for B and raw = a of a row of the pair sums: rank 2: g = B^-1 a;
    rank 1 (the smaller eigenvalue below RANK_RATIO x the larger: neighbours on a line):
    g = e (e . a) / lambda_1 along B's leading unit eigenvector e, the only direction the
    neighbours resolve; rank 0: g = 0."""
    bxx, bxy, byy, ax, ay = row[B_XX], row[B_XY], row[B_YY], row[RAW], row[RAW + 1]
    half = 0.5 * (bxx + byy)
    spread = math.sqrt(0.25 * (bxx - byy) ** 2 + bxy * bxy)
    large = half + spread
    if not large > 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0
    if half - spread > RANK_RATIO * large:
        det = bxx * byy - bxy * bxy
        return (byy * ax - bxy * ay) / det, (bxx * ay - bxy * ax) / det, 0.0, 0.0, 2
    ex, ey = bxy, large - bxx  # (B - large I) e = 0, from either row: the longer (not 0 here)
    if ex * ex + ey * ey < (large - byy) ** 2 + bxy * bxy:
        ex, ey = large - byy, bxy
    size = math.sqrt(ex * ex + ey * ey)
    ex /= size
    ey /= size
    along = (ex * ax + ey * ay) / large
    return along * ex, along * ey, ex, ey, 1


@njit(cache=True)
def _solve(sums, grad_t):
    """grad_t = B_i^-1 raw_i; NaN where B_i is not of rank 2. Returns the number of those."""
    bad = 0
    for i in range(sums.shape[0]):
        gx, gy, _, _, rank = _resolved(sums[i])
        if rank < 2:
            gx = gy = np.nan
            bad += 1
        grad_t[i, 0] = gx
        grad_t[i, 1] = gy
    return bad


@njit(cache=True)
def _shift(x, y, T, sums, D, largest, L, x_new, y_new, T_new):
    """dr = -D grad C, projected on the directions B_i resolves (none: no shift), clipped to
    |dr| <= largest if largest > 0; positions wrapped into [0, L); T + dr . grad T."""
    for i in range(x.size):
        gx, gy, ex, ey, rank = _resolved(sums[i])
        sx = -D * sums[i, GRAD_C]
        sy = -D * sums[i, GRAD_C + 1]
        if rank == 1:
            along = sx * ex + sy * ey
            sx = along * ex
            sy = along * ey
        elif rank == 0:
            sx = sy = 0.0
        if largest > 0.0:
            size = math.sqrt(sx * sx + sy * sy)
            if size > largest:
                sx *= largest / size
                sy *= largest / size
        T_new[i] = T[i] + sx * gx + sy * gy
        x_new[i] = wrapped(x[i] + sx, L)
        y_new[i] = wrapped(y[i] + sy, L)


def _sums(x, y, T, pi, pj, kernel_flag, h, volume, L):
    """(x, y, T as contiguous float arrays, the pair sums)."""
    x, y, T = (np.ascontiguousarray(v, float) for v in (x, y, T))
    sums = np.empty((x.size, SUM_COLUMNS))
    _pair_sums(x, y, T, np.ascontiguousarray(pi), np.ascontiguousarray(pj), int(kernel_flag), float(h),
               float(volume), float(L), sums)
    return x, y, T, sums


def renormalised_gradient(x, y, T, pi, pj, kernel_flag, h, volume, L):
    """grad T (K / cm, shape (N, 2)) at the particles by the renormalised SPH gradient (module
    docstring), exact on linear fields where B_i is invertible. (pi, pj): each unordered pair once
    (pairs beyond the support add nothing), offsets by the minimum image in x and y (period L, cm);
    h (cm), volume (cm^2), kernel_flag as ``kernels.KERNEL_FLAGS``. Raises ``ValueError`` if some B_i
    is singular (a particle with no neighbours, or all of them on a line)."""
    sums = _sums(x, y, T, pi, pj, kernel_flag, h, volume, L)[3]
    grad_t = np.empty((sums.shape[0], 2))
    bad = _solve(sums, grad_t)
    if bad:
        raise ValueError(f"{bad} particles have a singular gradient moment matrix B_i")
    return grad_t


def fickian_shift(x, y, T, pi, pj, kernel_flag, h, volume, L, coefficient=DEFAULT_SHIFT_COEFFICIENT,
                  limit=None):
    """One Fickian shift (module docstring): (x_new, y_new, T_new), new arrays, positions wrapped
    into [0, L) (cm). dr_i = -coefficient h^2 grad C_i, its length clipped to limit sqrt(volume) if
    ``limit`` (a fraction of the spacing) is given; T_new = T + dr . grad T (renormalised). A
    particle whose neighbours lie on a line moves only along it (the one direction its gradient is
    known in), one without neighbours not at all. Arguments as ``renormalised_gradient``; the pairs
    are those at (x, y), sorted by pi (as ``neighbour_lists.periodic_pairs`` gives them) for speed."""
    x, y, T, sums = _sums(x, y, T, pi, pj, kernel_flag, h, volume, L)
    x_new, y_new, T_new = (np.empty(x.size) for _ in range(3))
    largest = 0.0 if limit is None else float(limit) * math.sqrt(volume)
    _shift(x, y, T, sums, float(coefficient) * h * h, largest, float(L), x_new, y_new, T_new)
    return x_new, y_new, T_new
