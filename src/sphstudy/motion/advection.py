"""Grid schemes for heat carried by a flow: T_t + div(u T) = alpha (T_xx + T_yy), for plane
Couette flow (walled in y) and for a divergence-free flow on the grid periodic in x and y.

Plane Couette flow. The flow is u(y) = gamma (y - H/2) on x periodic in [0, Lx), y in [0, H], with
the walls y = 0 and y = H held (T = 0 in the study). Two discretisations on the same lattice:

* the Eulerian grid (``advection_diffusion_rhs``): a conservative finite-volume flux difference
  along x per row (MUSCL with the MC limiter, or WENO5-JS), plus alpha times the 5-point Laplacian;
* the co-moving (sheared) grid xi = x - gamma t (y - H/2) (``comoving_rhs``), on which the problem
  is pure anisotropic diffusion. This "Lagrangian grid" exists only because the flow is linear.

Index conventions (both): the state T has shape (ny, nx), C-contiguous float64. Row j is
y_j = j dx (ny = n, dx = H / (n - 1)); rows 0 and ny - 1 are the held walls, whose ``out`` is 0 and
whose values the Laplacian of rows 1 and ny - 2 reads. Column i is x_i = i dx (or xi_i = i dx),
periodic with nx = Lx / dx (no duplicate column): column -1 is column nx - 1. The values are read
as cell averages by the finite-volume reconstructions (for a smooth field the point values are
advanced to the same order, since averaging commutes with translation along x).

The periodic grid (the cellular scene; ``periodic_advection_diffusion_rhs``). T has shape (n, n),
T[j, i] at (x_i, y_j) = (i dx, j dx), dx = L / n, periodic both ways; the velocity lives on the
faces, from differences of a stream function at the corners (``faces_from_stream_function``,
``taylor_green_faces``), so the discrete flow is divergence-free. The same MUSCL-MC or WENO5-JS
face values, per face on the upwind side of its velocity, in x along rows and in y along columns;
the values are read as point values (the finite-difference form: its docstring gives the orders).

The functions are serial numba loops taking plain arrays and integer flags; they write into
``out`` and return nothing; ``scheme`` is a flag of ``grid_schemes``, where the explicit time-step
bounds are.
"""
import numpy as np
from numba import njit

from ..common import jit_cache  # noqa: F401  (first: sets numba's cache folder before any @njit)
from .grid_schemes import MUSCL, WENO5

# WENO5-JS constants (Jiang & Shu 1996; Shu 1998, NASA/CR-97-206253, eqs. 2.10-2.17 and 2.20).
WENO_EPS = 1e-6
_D0, _D1, _D2 = 0.1, 0.6, 0.3

# Columns of periodic padding on each side of a row: WENO5 reads 3 cells beyond an interface.
_PAD = 3


@njit(cache=True)
def _mc_slope(back, forward):
    """Monotonized-central limited slope (times dx) from the one-sided differences.

    sigma = minmod((back + forward) / 2, 2 back, 2 forward): 0 unless both differences have the
    same sign (LeVeque, Finite Volume Methods for Hyperbolic Problems, 2002, eq. 6.29).
    """
    if back * forward <= 0.0:
        return 0.0
    slope = min(abs(0.5 * (back + forward)), 2.0 * abs(back), 2.0 * abs(forward))
    return slope if back > 0.0 else -slope


@njit(cache=True)
def _weno5_left(vm2, vm1, v0, vp1, vp2):
    """WENO5-JS value at the right face of cell 0 from the cell averages v_-2 .. v_2.

    v^-_{i+1/2} = sum_k omega_k q_k with the three third-order candidates
    q_0 = (2 v_-2 - 7 v_-1 + 11 v_0)/6, q_1 = (-v_-1 + 5 v_0 + 2 v_1)/6,
    q_2 = (2 v_0 + 5 v_1 - v_2)/6, smoothness indicators
    beta_0 = 13/12 (v_-2 - 2 v_-1 + v_0)^2 + 1/4 (v_-2 - 4 v_-1 + 3 v_0)^2,
    beta_1 = 13/12 (v_-1 - 2 v_0 + v_1)^2 + 1/4 (v_-1 - v_1)^2,
    beta_2 = 13/12 (v_0 - 2 v_1 + v_2)^2 + 1/4 (3 v_0 - 4 v_1 + v_2)^2,
    and omega_k = a_k / sum a, a_k = d_k / (eps + beta_k)^2, d = (1/10, 6/10, 3/10), eps = 1e-6
    (Jiang & Shu 1996; Shu 1998, NASA/CR-97-206253, section 2.2). The face value from the right,
    v^+_{i-1/2}, is the same function of the cells in reverse order.
    """
    q0 = (2.0 * vm2 - 7.0 * vm1 + 11.0 * v0) / 6.0
    q1 = (-vm1 + 5.0 * v0 + 2.0 * vp1) / 6.0
    q2 = (2.0 * v0 + 5.0 * vp1 - vp2) / 6.0
    c = 13.0 / 12.0
    b0 = c * (vm2 - 2.0 * vm1 + v0) ** 2 + 0.25 * (vm2 - 4.0 * vm1 + 3.0 * v0) ** 2
    b1 = c * (vm1 - 2.0 * v0 + vp1) ** 2 + 0.25 * (vm1 - vp1) ** 2
    b2 = c * (v0 - 2.0 * vp1 + vp2) ** 2 + 0.25 * (3.0 * v0 - 4.0 * vp1 + vp2) ** 2
    a0 = _D0 / (WENO_EPS + b0) ** 2
    a1 = _D1 / (WENO_EPS + b1) ** 2
    a2 = _D2 / (WENO_EPS + b2) ** 2
    return (a0 * q0 + a1 * q1 + a2 * q2) / (a0 + a1 + a2)


@njit(cache=True)
def _upwind_face(pad, k, speed, scheme):
    """The value at the face between pad[k] and pad[k + 1], reconstructed on the upwind side.

    For speed > 0 from the left (cell k: WENO5 cells k-2 .. k+2, MUSCL cells k-1 .. k+1), for
    speed < 0 from the right (cell k + 1, mirrored stencil); ``scheme`` MUSCL or WENO5.
    """
    if scheme == WENO5:
        if speed > 0.0:
            return _weno5_left(pad[k - 2], pad[k - 1], pad[k], pad[k + 1], pad[k + 2])
        return _weno5_left(pad[k + 3], pad[k + 2], pad[k + 1], pad[k], pad[k - 1])
    if speed > 0.0:
        return pad[k] + 0.5 * _mc_slope(pad[k] - pad[k - 1], pad[k + 1] - pad[k])
    return pad[k + 1] - 0.5 * _mc_slope(pad[k + 1] - pad[k], pad[k + 2] - pad[k + 1])


@njit(cache=True)
def _pad_periodic(T_line, pad):
    """pad[k + 3] = T_line[k mod m] for k = -3 .. m + 2 (m = T_line.size): a periodic line with
    the 3 cells WENO5 reads beyond its ends."""
    m = T_line.shape[0]
    for i in range(m):
        pad[i + _PAD] = T_line[i]
    for k in range(_PAD):
        pad[k] = T_line[m - _PAD + k]
        pad[m + _PAD + k] = T_line[k]


@njit(cache=True)
def _row_fluxes(pad, uj, scheme, flux):
    """flux[i] = u_j T_{i+1/2}, the upwind interface flux at x_{i+1/2}, i = 0 .. nx - 1.

    pad[k + 3] = T_j[k mod nx] for k = -3 .. nx + 2. For u_j > 0 the interface value is
    reconstructed from the left (cell i, WENO5 cells i-2 .. i+2, MUSCL cells i-1 .. i+1), for
    u_j < 0 from the right (cell i+1, mirrored stencil); u_j = 0 gives no flux.
    """
    nx = flux.shape[0]
    if uj == 0.0:
        for i in range(nx):
            flux[i] = 0.0
        return
    for i in range(nx):
        flux[i] = uj * _upwind_face(pad, i + _PAD, uj, scheme)


@njit(cache=True)
def advection_diffusion_rhs(T, u, dx, alpha, scheme, out):
    """Eulerian right-hand side out = -(d/dx)(u T) + alpha (T_xx + T_yy) on the lattice.

    Per interior row j (1 <= j <= ny - 2), with u_j = u[j] constant along the row:
    out[j, i] = -(F_{i+1/2} - F_{i-1/2}) / dx
                + alpha (T[j, i-1] + T[j, i+1] + T[j-1, i] + T[j+1, i] - 4 T[j, i]) / dx^2,
    with F_{i+1/2} = u_j T_{i+1/2}, the interface value reconstructed on the upwind side of u_j
    (``scheme`` = MUSCL: MUSCL with the monotonized-central limiter, LeVeque, Finite Volume
    Methods for Hyperbolic Problems, 2002, ch. 6; WENO5: WENO5-JS, Jiang & Shu 1996, eps = 1e-6,
    p = 2). The flux difference telescopes: with alpha = 0 each row of ``out`` sums to zero.
    Columns are periodic (column -1 is nx - 1); rows 0 and ny - 1 are held (out = 0 there) and
    are read by the Laplacian of rows 1 and ny - 2.

    Parameters: T (ny, nx) float64; u (ny,) the row velocities; dx the spacing (in x and y);
    alpha the diffusivity; scheme MUSCL (0) or WENO5 (1); out (ny, nx) float64, written.
    """
    ny, nx = T.shape
    pad = np.empty(nx + 2 * _PAD)
    flux = np.empty(nx)
    inv_dx = 1.0 / dx
    diff = alpha / (dx * dx)
    for i in range(nx):
        out[0, i] = 0.0
        out[ny - 1, i] = 0.0
    for j in range(1, ny - 1):
        _pad_periodic(T[j], pad)
        _row_fluxes(pad, u[j], scheme, flux)
        for i in range(nx):
            k = i + _PAD
            lap = pad[k - 1] + pad[k + 1] + T[j - 1, i] + T[j + 1, i] - 4.0 * pad[k]
            back = flux[i - 1] if i > 0 else flux[nx - 1]
            out[j, i] = -(flux[i] - back) * inv_dx + diff * lap


@njit(cache=True)
def comoving_rhs(T, strain, dx, alpha, out):
    """Co-moving (sheared-grid) right-hand side: pure anisotropic diffusion.

    With xi = x - gamma t (y - H/2) and theta(xi, y, t) = T(x, y, t): T_t + u T_x = theta_t,
    T_x = theta_xi and T_y = theta_y - s theta_xi, s = gamma t (the strain), so
    theta_t = alpha [(1 + s^2) theta_xixi - 2 s theta_xiy + theta_yy]. Discretised by second-order
    central differences, the mixed derivative by the 4-corner stencil:
    out[j, i] = alpha / dx^2 [(1 + s^2)(T[j, i-1] - 2 T[j, i] + T[j, i+1])
                              + (T[j-1, i] - 2 T[j, i] + T[j+1, i])
                              - (s / 2)(T[j+1, i+1] - T[j-1, i+1] - T[j+1, i-1] + T[j-1, i-1])].
    Columns (xi_i = i dx) are periodic with period Lx = nx dx: the shear shifts each row along x,
    so theta is periodic in xi with the same period. Rows 0 and ny - 1 are held (out = 0).

    Parameters: T (ny, nx) float64 (theta); strain s = gamma t; dx; alpha; out (ny, nx), written.
    """
    ny, nx = T.shape
    cxx = alpha * (1.0 + strain * strain) / (dx * dx)
    cyy = alpha / (dx * dx)
    cxy = -0.5 * alpha * strain / (dx * dx)
    for i in range(nx):
        out[0, i] = 0.0
        out[ny - 1, i] = 0.0
    for j in range(1, ny - 1):
        for i in range(nx):
            w = i - 1 if i > 0 else nx - 1
            e = i + 1 if i < nx - 1 else 0
            c = T[j, i]
            out[j, i] = (cxx * (T[j, w] - 2.0 * c + T[j, e])
                         + cyy * (T[j - 1, i] - 2.0 * c + T[j + 1, i])
                         + cxy * (T[j + 1, e] - T[j - 1, e] - T[j + 1, w] + T[j - 1, w]))


def faces_from_stream_function(psi, dx):
    """Face velocities of a periodic grid from the stream function at the cell corners: the
    discrete flow is divergence-free by construction (to round-off).

    psi[j, i] is psi at the corner (x_{i+1/2}, y_{j+1/2}) (cm^2/s). Returns (u_face, v_face), each
    (ny, nx) C-contiguous float64 (cm/s): u_face[j, i] at the x-face (x_{i+1/2}, y_j),
    u = (psi[j, i] - psi[j-1, i]) / dx, and v_face[j, i] at the y-face (x_i, y_{j+1/2}),
    v = -(psi[j, i] - psi[j, i-1]) / dx (index -1 is the last: periodic). Each cell's outflow
    u_face[j, i] - u_face[j, i-1] + v_face[j, i] - v_face[j-1, i] telescopes to zero.
    """
    u_face = (psi - np.roll(psi, 1, axis=0)) / dx
    v_face = -(psi - np.roll(psi, 1, axis=1)) / dx
    return np.ascontiguousarray(u_face), np.ascontiguousarray(v_face)


def taylor_green_faces(n, L, U0):
    """Face velocities (u_face, v_face) (cm/s) of the Taylor-Green cellular flow on the periodic
    n x n grid of [0, L)^2 (L in cm, U0 in cm/s), dx = L / n, with the conventions of
    ``faces_from_stream_function``: u_face[j, i] at (x_{i+1/2}, y_j), v_face[j, i] at
    (x_i, y_{j+1/2}).

    psi = (U0 L / 2 pi) sin(k x) sin(k y), k = 2 pi / L, sampled at the corners. The differences are
    the face averages of u = (U0 sin kx cos ky, -U0 cos kx sin ky): the point velocity at the face
    centre times sinc = sin(k dx / 2) / (k dx / 2), slower by (k dx)^2 / 24 to leading order.
    """
    dx = L / n
    k = 2.0 * np.pi / L
    corner = (np.arange(n) + 0.5) * dx
    psi = (U0 / k) * np.sin(k * corner)[None, :] * np.sin(k * corner)[:, None]
    return faces_from_stream_function(psi, dx)


@njit(cache=True)
def _line_fluxes(pad, speed, scheme, flux):
    """flux[i] = speed[i] T_{i+1/2} on a periodic line (pad as ``_pad_periodic`` leaves it), each
    face's value reconstructed on the upwind side of its own speed (no flux where speed = 0)."""
    for i in range(flux.shape[0]):
        s = speed[i]
        flux[i] = s * _upwind_face(pad, i + _PAD, s, scheme) if s != 0.0 else 0.0


@njit(cache=True)
def periodic_advection_diffusion_rhs(T, u_face, v_face, dx, alpha, scheme, out):
    """Right-hand side out = -div(u T) + alpha (T_xx + T_yy) on the grid periodic in x and y.

    out[j, i] = -(F_{i+1/2,j} - F_{i-1/2,j} + G_{i,j+1/2} - G_{i,j-1/2}) / dx
                + alpha (T[j, i-1] + T[j, i+1] + T[j-1, i] + T[j+1, i] - 4 T[j, i]) / dx^2,
    F = u_face T_{i+1/2,j}, G = v_face T_{i,j+1/2}, the face values reconstructed along the row
    (column) on the upwind side of that face's own velocity by ``scheme`` (MUSCL-MC or WENO5-JS,
    as in ``advection_diffusion_rhs``). Indices are periodic in both directions. The flux
    differences telescope: with alpha = 0, out sums to zero; a uniform field gives out = 0 up to
    its value times the round-off of the faces' divergence.

    Reading and order: the values are point values at the nodes, and the face values are
    reconstructed dimension by dimension from them (the finite-difference form of Shu 1998,
    NASA/CR-97-206253, sec. 2.3, whose order does not drop in 2-D: no quadrature over faces).
    For a constant velocity u T_{i+1/2} is exactly that form's flux of f = u T (upwinding is the
    exact flux splitting), so WENO5 is fifth order and MUSCL second. For a varying velocity the
    flux is the face velocity times the face value, not the reconstruction of the node fluxes
    u_i T_i: the two differ by dx^2/24 (u'' T + 2 u' T') + O(dx^4), and the face velocity of
    ``faces_from_stream_function`` is a face average, so both schemes are formally second order
    (WENO5 with a much smaller error, which only these terms carry). That is the price of an exactly
    conservative, discretely divergence-free flux form, which keeps a uniform field uniform and
    MUSCL within the maximum principle (a cell-average reading has the same order 2 without flux
    quadrature).

    Parameters: T (ny, nx) float64, T[j, i] at (x_i, y_j) = (i dx, j dx); u_face, v_face (ny, nx)
    float64 (``faces_from_stream_function``'s conventions); dx the spacing (in x and y); alpha the
    diffusivity; scheme MUSCL (0) or WENO5 (1); out (ny, nx) float64, written.
    """
    ny, nx = T.shape
    inv_dx = 1.0 / dx
    diff = alpha / (dx * dx)
    pad = np.empty(nx + 2 * _PAD)
    flux = np.empty(nx)
    for j in range(ny):
        _pad_periodic(T[j], pad)
        _line_fluxes(pad, u_face[j], scheme, flux)
        for i in range(nx):
            k = i + _PAD
            back = flux[i - 1] if i > 0 else flux[nx - 1]
            lap = pad[k - 1] - 2.0 * pad[k] + pad[k + 1]
            out[j, i] = -(flux[i] - back) * inv_dx + diff * lap
    pad = np.empty(ny + 2 * _PAD)
    flux = np.empty(ny)
    speed = np.empty(ny)
    for i in range(nx):
        _pad_periodic(T[:, i], pad)
        for j in range(ny):
            speed[j] = v_face[j, i]
        _line_fluxes(pad, speed, scheme, flux)
        for j in range(ny):
            k = j + _PAD
            back = flux[j - 1] if j > 0 else flux[ny - 1]
            lap = pad[k - 1] - 2.0 * pad[k] + pad[k + 1]
            out[j, i] += -(flux[j] - back) * inv_dx + diff * lap
