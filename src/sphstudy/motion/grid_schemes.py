"""The grid schemes a case may choose for heat carried by a flow (``ADVECTION``: the name of each
and the integer flag ``advection``'s compiled right-hand sides take) and the explicit time-step
bounds they come with: the advective CFL limit per scheme and the central diffusion's. Plain data
and arithmetic: a case's checks and the cost model read them without numba.
"""
import math

# The reconstruction flags of ``advection.advection_diffusion_rhs`` and its periodic twin.
MUSCL = 0
WENO5 = 1
SCHEMES = {"muscl": MUSCL, "weno5": WENO5}
# Every grid treatment of the flow a case may choose: the two reconstructions, or the co-moving
# grid (``advection.comoving_rhs``; no reconstruction, so no flag of advection_diffusion_rhs).
COMOVING = -1
ADVECTION = {**SCHEMES, "comoving": COMOVING}

# The advective CFL number u_max dt / dx used with SSP-RK3, per scheme (see advective_limit).
CFL = {MUSCL: 0.5, WENO5: 0.8}

# The real stability interval [-2.5127, 0] of SSP-RK3 (the third-order Taylor polynomial
# 1 + z + z^2/2 + z^3/6 has |R(z)| <= 1 on the negative real axis down to z = -2.5127).
SSP_RK3_INTERVAL = 2.5127


def advective_limit(u_max, dx, scheme, v_max=0.0):
    """Largest SSP-RK3 time step for the advective part: dt = CFL dx / (|u_max| + |v_max|), inf if
    both are 0 (v_max, the largest |v|, is 0 for the rows of Couette flow).

    MUSCL (CFL 0.5): the semi-discrete MUSCL update with a limiter phi in the TVD region
    (0 <= phi(r) <= 2, 0 <= phi(r)/r <= 2, which MC satisfies) is T_i - nu C (T_i - T_{i-1}) with
    0 <= C <= 2 under forward Euler, hence TVD for nu <= 1/2 (Harten 1983); SSP-RK3 has SSP
    coefficient 1 (Gottlieb & Shu 1998), so it keeps that TVD bound at CFL 0.5.
    WENO5 (CFL 0.8): no TVD bound exists; the linear (optimal-weight) fifth-order upwind scheme
    with SSP-RK3 is von-Neumann stable up to CFL ~ 1.43 (measured in tests/test_advection.py), and
    0.8 is the customary margin for the nonlinear weights (Shu 1998 uses 0.5-1 with RK3).
    In 2-D (``periodic_advection_diffusion_rhs``) the bound is on (u_max + v_max) dt / dx. MUSCL:
    with a discretely divergence-free flow each cell's forward-Euler update is T plus
    dt/dx sum_faces |u_f| mu_f (T_neighbour - T), 0 <= mu_f <= 1 (an inflow face value lies between
    the two cells, an outflow one's deviation is bounded by the back difference), and
    sum_faces |u_f| <= 2 (u_max + v_max): a convex combination, so the maximum principle holds, at
    (u_max + v_max) dt / dx <= 1/2. WENO5: a constant-velocity symbol is (u_max + v_max) times a
    convex combination of two 1-D symbols; the 2-D linear limit is measured in
    tests/test_cellular_grid.py.
    """
    speed = abs(u_max) + abs(v_max)
    if speed == 0.0:
        return math.inf
    return CFL[scheme] * dx / speed


def diffusive_limit(alpha, dx, strain_max=0.0, interval=SSP_RK3_INTERVAL):
    """Largest explicit time step for the central diffusion: dt = interval / rho (inf if alpha = 0).

    rho = alpha (8 + 4 s^2 + 2 |s|) / dx^2, s = strain_max, bounds the spectral radius of both
    operators: at s = 0 it is 8 alpha / dx^2, that of the 5-point Laplacian (on the walled lattice,
    and on the grid periodic in x and y, where it is attained for even n); for the co-moving
    operator it is Gershgorin's bound, |diagonal| + sum |off-diagonal|
    = 2 alpha (2 (1 + s^2) + 2)/dx^2 + 4 alpha |s| / (2 dx^2). The operators are symmetric
    negative semi-definite (symbol alpha [(1 + s^2) X^2 + Y^2 - 2 s X Y cos(a/2) cos(b/2)] >= 0,
    X = 2 sin(a/2), Y = 2 sin(b/2)), so their spectra lie on [-rho, 0] and the step needs only the
    integrator's real stability interval ``interval`` (SSP-RK3: 2.5127; forward Euler: 2).
    """
    if alpha == 0.0:
        return math.inf
    s = abs(strain_max)
    return interval * dx * dx / (alpha * (8.0 + 4.0 * s * s + 2.0 * s))
