"""Lagrangian SPH for heat carried by a flow: moving particles, neighbour lists that follow them,
numba right-hand sides at the particles' current positions.

The split is PySPH's: the motion says where the particles are, the neighbour search follows them,
and the Laplacians (``brookshaw_rhs``, ``consistent_rhs``) read positions and never know that they
moved. Two scenes use it:
- plane Couette flow (``scenes.couette.channel_particles``): the particles move along x with a
  velocity fixed per particle (a function of its row), periodic in x on [0, Lx); y never changes.
  The positions are known in closed form (``ShearMotion``), so the list (``VerletList``) is rebuilt
  on a schedule; ``MovingHeat`` composes the three into the ``f(t, u, out)`` an explicit integrator
  calls once per stage (the channel's cases take ``ShearedRowsHeat``, the same numbers by rows);
- the cellular flow: a box periodic in x and y, particles carried by the Taylor-Green velocity
  (``taylor_green``), their positions integrated with the temperatures (``FlowHeat``: the state is
  [T, x, y]), the list rebuilt when a particle has moved far enough (``DisplacementList``).
``disorder`` measures how far the flow has taken the particles from a lattice.

Periods: Lx, and Ly for y (``np.inf``: not periodic, as in the channel). Offsets are minimum images
(``_nearest``), which need the particles in the box or at most a quarter period outside it; the
searches and ``FlowHeat`` wrap the positions into it first.

Verlet list and its rebuild interval. The list holds every pair closer than reach + skin (minimum
image in x) at the positions of a time t_b. The row velocity u(y) is Lipschitz in y with constant
``ShearMotion.rate`` (gamma for Couette: linear in the fluid, and the held rows outside the walls
move slower than the linear profile would), and y never changes. So two particles with
|y_i - y_j| >= reach never interact, and for |y_i - y_j| < reach their separation (every periodic
image of it) changes in time tau by at most rate |y_i - y_j| |tau| < rate reach |tau|. A pair not in
the list (separation >= reach + skin at t_b) is therefore still outside the support (r >= reach,
where W = W' = 0) for

    |t - t_b| <= interval = skin / (rate reach).

The list is built at the positions of t_b = t + (1 - 1e-6) interval when asked at t outside its
window, so it serves [t, t + 2 interval) of a forward integration (strain gamma * 2 interval = 2 skin / reach at
rate gamma) before the next rebuild. Default skin: 0.4 reach (``DEFAULT_SKIN``; the trade-off of list
length against rebuilds is measured by benchmarks/moving_step.py and, for the cellular flow,
benchmarks/periodic_step.py).

Displacement list. Integrated positions have no closed form to schedule by; instead, while no
particle has moved more than skin / 2 since the build, no pair has approached by more than skin, so
the list (within reach + skin at the build) still holds every pair within reach.

Conventions of the pair arrays: each unordered pair once (int32): ``periodic_pairs`` and the Verlet
list give pi[k] < pj[k], sorted by (pi, pj); the displacement list gives runs of one pi in no
particular order (the right-hand sides need no more, and the sort costs as much as the search). The
right-hand sides skip pairs at r >= the kernel's support exactly (they contribute nothing), so a
list may hold pairs farther apart (the skin). Held particles are passed through the full
temperature array: T has one entry per particle, the held ones at their held value; ``evolving``
(index array) maps the slot k of ``out`` to particle evolving[k], and only those slots are written.
"""
import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.spatial import cKDTree

from ..common import jit_cache  # noqa: F401  (first: sets numba's cache folder before any @njit)
from ..sph.neighbours import bin_points

KERNEL_FLAGS = {"cubic_spline": 0, "wendland_c2": 1, "quintic_spline": 2}
SUPPORT_FACTORS = np.array([2.0, 2.0, 3.0])  # support radius / h, indexed by flag
DEFAULT_SKIN = 0.4  # skin / reach
# A moment matrix whose Jacobi-scaled (unit-diagonal) Cholesky factorisation meets a pivot below
# this is flagged singular (each pivot bounds the smallest eigenvalue of the scaled matrix from above).
SMALLEST_PIVOT = 1e-10


# ----------------------------------------------------------------------------------------- kernels
# Written in truncated powers (s)_+ = max(s, 0), branch-free: the pair loops below evaluate them on
# every listed pair, and a branch on r < support mispredicts on about half of a Verlet list's pairs.
# Beyond the support every term is an exact 0.0, so such pairs add exactly nothing.
@njit(cache=True, inline="always")
def _shape(flag, R):
    """f(R) of kernel ``flag``: W = norm(h) f(r / h)."""
    if flag == 0:  # cubic B-spline: [(2 - R)_+^3 - 4 (1 - R)_+^3] / 6
        a = max(2.0 - R, 0.0)
        b = max(1.0 - R, 0.0)
        return (a * a * a - 4.0 * b * b * b) / 6.0
    if flag == 1:  # Wendland C2: (1 - R/2)_+^4 (2 R + 1)
        a = max(1.0 - 0.5 * R, 0.0)
        a2 = a * a
        return a2 * a2 * (2.0 * R + 1.0)
    a = max(3.0 - R, 0.0)  # quintic: (3 - R)_+^5 - 6 (2 - R)_+^5 + 15 (1 - R)_+^5
    b = max(2.0 - R, 0.0)
    c = max(1.0 - R, 0.0)
    a2, b2, c2 = a * a, b * b, c * c
    return a2 * a2 * a - 6.0 * b2 * b2 * b + 15.0 * c2 * c2 * c


@njit(cache=True, inline="always")
def _slope(flag, R):
    """f'(R) of kernel ``flag``: dW/dr = norm(h) f'(r / h) / h."""
    if flag == 0:
        a = max(2.0 - R, 0.0)
        b = max(1.0 - R, 0.0)
        return -0.5 * a * a + 2.0 * b * b
    if flag == 1:
        a = max(1.0 - 0.5 * R, 0.0)
        return -5.0 * R * a * a * a
    a = max(3.0 - R, 0.0)
    b = max(2.0 - R, 0.0)
    c = max(1.0 - R, 0.0)
    a2, b2, c2 = a * a, b * b, c * c
    return -5.0 * (a2 * a2 - 6.0 * b2 * b2 + 15.0 * c2 * c2)


@njit(cache=True)
def kernel_norm(flag, h):
    """The 2-D normalisation (cm^-2) of kernel ``flag``."""
    if flag == 0:
        return 15.0 / (7.0 * math.pi * h * h)
    if flag == 1:
        return 7.0 / (4.0 * math.pi * h * h)
    return 7.0 / (478.0 * math.pi * h * h)


@njit(cache=True)
def kernel_w(flag, r, h):
    """W(r, h) (cm^-2) of kernel ``flag`` (``KERNEL_FLAGS``), as ``kernels.KERNELS[name].value``;
    exactly 0 from r = support on (r / h may round below the support factor there)."""
    if r >= SUPPORT_FACTORS[flag] * h:
        return 0.0
    return kernel_norm(flag, h) * _shape(flag, r / h)


@njit(cache=True)
def kernel_dwdr(flag, r, h):
    """dW/dr (cm^-3) of kernel ``flag``, as ``kernels.KERNELS[name].dwdr``; exactly 0 from the
    support on."""
    if r >= SUPPORT_FACTORS[flag] * h:
        return 0.0
    return kernel_norm(flag, h) / h * _slope(flag, r / h)


@njit(cache=True)
def kernel_arrays(flag, r, h):
    """(W, dW/dr) of kernel ``flag`` on an array of distances (for checks; the RHS call the scalars)."""
    w = np.empty(r.size)
    dw = np.empty(r.size)
    for k in range(r.size):
        w[k] = kernel_w(flag, r[k], h)
        dw[k] = kernel_dwdr(flag, r[k], h)
    return w, dw


# ------------------------------------------------------------------------------------------ motion
@dataclass(frozen=True)
class ShearMotion:
    """Particles moving along x with a velocity fixed per particle, periodic in x on [0, Lx).

    x0, y0: starting positions (every particle, held rows included); u: each particle's x velocity.
    """

    x0: np.ndarray
    y0: np.ndarray
    u: np.ndarray
    Lx: float

    def positions(self, t):
        """(x, y) at time t: x = x0 + u t wrapped into [0, Lx), y = y0 (new arrays)."""
        x = np.empty_like(self.x0)
        _advance(self.x0, self.u, t, self.Lx, x)
        return x, self.y0.copy()

    def x_into(self, t, x):
        """x at time t written into ``x`` (no allocation; y is ``y0``)."""
        _advance(self.x0, self.u, t, self.Lx, x)

    @property
    def rate(self):
        """Lipschitz constant of u in y (s^-1): the largest |du / dy| between consecutive distinct
        y. |u_i - u_j| <= rate |y_i - y_j| for every pair, which fixes the Verlet list's interval."""
        y, first = np.unique(self.y0, return_index=True)
        if y.size < 2:
            return 0.0
        u = self.u[first]
        if not all(np.ptp(self.u[self.y0 == yy]) == 0 for yy in y):
            raise ValueError("the velocity must be one per row (a function of y)")
        return float(np.max(np.abs(np.diff(u)) / np.diff(y)))


@njit(cache=True, inline="always")
def _wrapped(v, L):
    """v wrapped into [0, L) (the period L); v itself when it lies there."""
    if 0.0 <= v < L:
        return v
    v = v % L
    return v if v < L else 0.0  # % of a tiny negative number can round to L


@njit(cache=True)
def _advance(x0, u, t, Lx, x):
    for p in range(x0.size):
        x[p] = _wrapped(x0[p] + u[p] * t, Lx)
    return x


@njit(cache=True)
def wrap_into(v, L, out):
    """out = v wrapped into [0, L) (no allocation: positions an integrator carried past the box).
    Copied when all lie inside, as they mostly do: in one loop the compiler evaluates the modulo of
    ``_wrapped`` for every entry (it vectorises both branches), twenty times the copy's cost."""
    outside = False
    for p in range(v.size):
        out[p] = v[p]
        outside |= (v[p] < 0.0) | (v[p] >= L)
    if outside:
        for p in range(v.size):
            out[p] = _wrapped(v[p], L)
    return out


@njit(cache=True)
def taylor_green(x, y, U0, L, u, v):
    """The steady Taylor-Green cellular flow of the periodic box [0, L)^2 into u, v (cm s-1):
    u = U0 sin(kx) cos(ky), v = -U0 cos(kx) sin(ky), k = 2 pi / L, the curl of the stream function
    psi = (U0 / k) sin(kx) sin(ky) (u = dpsi/dy, v = -dpsi/dx); four counter-rotating cells,
    divergence-free. x, y: cm."""
    k = 2.0 * math.pi / L
    for p in range(x.size):
        ax = k * x[p]
        ay = k * y[p]
        sx, cx = math.sin(ax), math.cos(ax)
        sy, cy = math.sin(ay), math.cos(ay)
        u[p] = U0 * sx * cy
        v[p] = -U0 * cx * sy
    return u, v


# ----------------------------------------------------------------------------- periodic cell list
CELLS_PER_RADIUS = 2  # cells radius / 2 wide: the (2 x 2 + 1)^2 stencil spans 6.25 radius^2, not 9


@njit(cache=True, inline="always")
def _stencil_runs(c, ncx, ncy, periodic, start, runs):
    """The cells around cell c (rows and columns within CELLS_PER_RADIUS, wrapping in x, and in y
    if ``periodic``) as runs of slots [runs[e, 0], runs[e, 1]), one per row, two where the row
    wraps in x; returns their number."""
    m = CELLS_PER_RADIUS
    cy, cx = c // ncx, c % ncx
    e = 0
    for oy in range(-m, m + 1):
        yy = (cy + oy) % ncy if periodic else cy + oy
        if 0 <= yy < ncy:
            row = yy * ncx
            lo, hi = cx - m, cx + m + 1
            for a, b in ((max(lo, 0), min(hi, ncx)), (lo + ncx, ncx), (0, hi - ncx)):
                if a < b:
                    runs[e, 0] = start[row + a]
                    runs[e, 1] = start[row + b]
                    e += 1
    return e


@njit(cache=True)
def _cell_pairs(x, y, Lx, Ly, radius, ymax, needed, canonical, work):
    """Every unordered pair closer than ``radius`` (minimum image in x, and in y if Ly is finite),
    |y_i - y_j| < ymax, with a needed particle, as (pi, pj) int32.

    ``canonical``: pi < pj, sorted by (pi, pj); otherwise each pair once in runs of one pi (the
    right-hand sides' loops want no more), in no particular order: that skips a sort by particle
    number, which costs as much as the search. The positions are wrapped into the box [0, Lx) (and
    [0, Ly) when y is periodic; otherwise y spans its own range) and binned into cells at least
    radius / CELLS_PER_RADIUS wide, row by row; periodic directions need at least 3 radius (checked
    by the caller). Each particle, in cell order, meets the later ones in the cells around its own:
    a row of them is one run of the cell order (two where it wraps in x), so the inner loop reads
    contiguous positions. ``work``: int32 scratch for the candidate pairs plus one (written
    branch-free), reused across rebuilds (fresh megabytes fault their pages in on every rebuild); if
    it is shorter, returns empty pairs and the length it needs."""
    n = x.size
    m = CELLS_PER_RADIUS
    periodic = Ly < np.inf
    xw = wrap_into(x, Lx, np.empty(n))
    yw = wrap_into(y, Ly, np.empty(n)) if periodic else y
    ncx = int(m * Lx / radius)
    if periodic:
        y0, ncy = 0.0, int(m * Ly / radius)
        wy = Ly / ncy
    else:
        y0 = yw.min()
        wy = radius / m
        ncy = max(1, int(math.ceil((yw.max() - y0) / wy)))
    order, start = bin_points(xw, yw, 0.0, y0, Lx / ncx, wy, ncx, ncy)
    xs = np.empty(n)  # positions in cell order: the inner loop reads them contiguously
    ys = np.empty(n)
    keep = np.empty(n, np.bool_)
    for s in range(n):
        xs[s] = xw[order[s]]
        ys[s] = yw[order[s]]
        keep[s] = needed[order[s]]
    runs = np.zeros((2 * (2 * m + 1), 2), np.int64)
    candidates = -n  # ordered candidate pairs (s, t != s): each unordered one twice
    for c in range(ncx * ncy):
        for e in range(_stencil_runs(c, ncx, ncy, periodic, start, runs)):
            candidates += (start[c + 1] - start[c]) * (runs[e, 1] - runs[e, 0])
    size = candidates // 2 + 1
    if work.size < size:
        return np.empty(0, np.int32), np.empty(0, np.int32), size
    r2max = radius * radius
    y2max = ymax * ymax
    ends = np.empty(n, np.int64)  # slot s's partners: work[ends[s - 1]:ends[s]] (from slots t > s)
    k = 0
    for c in range(ncx * ncy):
        nruns = _stencil_runs(c, ncx, ncy, periodic, start, runs)
        for s in range(start[c], start[c + 1]):
            xq = xs[s]
            yq = ys[s]
            kq = keep[s]
            for e in range(nruns):
                for t in range(max(runs[e, 0], s + 1), runs[e, 1]):
                    ddx = _nearest(xq - xs[t], Lx)
                    ddy = _nearest(yq - ys[t], Ly)
                    work[k] = order[t]
                    # One conversion of the conditions' conjunction: a product of booleans compiles
                    # to a loop half as fast.
                    k += np.int64((ddx * ddx + ddy * ddy < r2max) & (ddy * ddy < y2max) & (kq | keep[t]))
            ends[s] = k
    pi = np.empty(k, np.int32)
    if not canonical:
        first = 0
        for s in range(n):
            pi[first:ends[s]] = order[s]
            first = ends[s]
        return pi, work[:k].copy(), 0
    pj = np.empty(k, np.int32)
    # By particle number: pi = the smaller, counted into place, then each pi's run sorted (a few
    # tens, by insertion).
    count = np.zeros(n + 1, np.int64)
    first = 0
    for s in range(n):
        for e in range(first, ends[s]):
            count[min(order[s], work[e]) + 1] += 1
        first = ends[s]
    for p in range(n):
        count[p + 1] += count[p]
    fill = count[:n].copy()
    first = 0
    for s in range(n):
        p = order[s]
        for e in range(first, ends[s]):
            q = work[e]
            a = min(p, q)
            pi[fill[a]] = a
            pj[fill[a]] = max(p, q)
            fill[a] += 1
        first = ends[s]
    for p in range(n):
        for a in range(count[p] + 1, count[p + 1]):
            v = pj[a]
            b = a - 1
            while b >= count[p] and pj[b] > v:
                pj[b + 1] = pj[b]
                b -= 1
            pj[b + 1] = v
    return pi, pj, 0


def periodic_pairs(x, y, Lx, radius, needed=None, ymax=np.inf, Ly=np.inf):
    """(pi, pj): every unordered pair with minimum-image distance < radius, pi < pj (int32, sorted
    by (pi, pj)); x periodic with period Lx, y with period Ly (inf: not periodic). Periodic
    coordinates may lie outside [0, L) (they are wrapped). Only pairs with |y_i - y_j| < ymax, and
    (``needed``: bool per particle) with at least one needed particle. Lx (and a finite Ly) >= 3
    radius."""
    if needed is None:
        needed = np.ones(x.size, np.bool_)
    return _pairs_with(x, y, Lx, radius, needed, ymax, np.empty(0, np.int32), Ly)[:2]


def _pairs_with(x, y, Lx, radius, needed, ymax, work, Ly=np.inf, canonical=True):
    """``periodic_pairs`` with a scratch buffer: (pi, pj, work), work grown if it was too short;
    ``canonical`` as ``_cell_pairs``'s."""
    _check_periods(Lx, Ly, radius)
    args = (np.ascontiguousarray(x, float), np.ascontiguousarray(y, float), float(Lx), float(Ly),
            float(radius), float(ymax), np.ascontiguousarray(needed, np.bool_), bool(canonical))
    pi, pj, wanted = _cell_pairs(*args, work)
    if wanted:
        work = np.empty(int(1.25 * wanted), np.int32)
        pi, pj, _ = _cell_pairs(*args, work)
    return pi, pj, work


def _check_periods(Lx, Ly, radius):
    """ValueError unless each period (cm; inf: none) is at least 3 search radii (the cells' need)."""
    for name, period in (("Lx", Lx), ("Ly", Ly)):
        if period < 3.0 * radius:
            raise ValueError(f"{name} = {period} < 3 x the search radius {radius}: too few cells across")


class VerletList:
    """The pairs within ``reach`` of moving particles, from a list within reach + skin rebuilt only
    when asked for a time outside its window (module doc).

    ``skin``: cm (default DEFAULT_SKIN * reach). ``needed``: as in ``periodic_pairs`` (e.g. the
    evolving particles: pairs of two held ones are never used). ``interval``: override of the
    validity interval skin / (rate reach), for checks only (a too long one misses pairs).
    ``pairs(t)`` returns (pi, pj), each unordered pair once, pi < pj, int32, sorted by (pi, pj),
    valid at t: it contains every pair closer than reach at t, and more: all pairs closer than
    reach + skin at t_b with |y_i - y_j| < reach (the others can never come within reach).
    """

    def __init__(self, motion, reach, skin=None, needed=None, interval=None):
        self.motion = motion
        self.reach = float(reach)
        self.skin = DEFAULT_SKIN * self.reach if skin is None else float(skin)
        self.needed = None if needed is None else np.asarray(needed, np.bool_)
        rate = motion.rate
        if interval is None:
            interval = np.inf if rate == 0.0 else self.skin / (rate * self.reach)
        self.interval = float(interval)
        self.rebuilds = 0
        self.built_at = None
        self._pairs = None
        self._work = np.empty(0, np.int32)
        # Positions carry round-off (x0 + u t, the wrap): search a hair wider than reach + skin.
        self.radius = (self.reach + self.skin) * (1.0 + 1e-12)
        if motion.Lx < 3.0 * self.radius:
            raise ValueError(f"Lx = {motion.Lx} < 3 x (reach + skin): too few cells across")

    def valid(self, t):
        return self.built_at is not None and abs(t - self.built_at) <= self.interval

    def pairs(self, t):
        if not self.valid(t):
            # Centred ahead, so that the window [t - 1e-6 interval, t + 1.999999 interval] serves
            # a forward run; the margin keeps t itself inside when a caller recomputes it with
            # round-off (s dt + dt against (s + 1) dt).
            self.rebuild(t + (self.interval * (1.0 - 1e-6) if np.isfinite(self.interval) else 0.0))
        return self._pairs

    def rebuild(self, t_b):
        """Build the list at the positions of time t_b (usually called by ``pairs``)."""
        x, y = self.motion.positions(t_b)
        # y never changes: a pair |y_i - y_j| >= reach apart never comes within reach (module doc).
        needed = np.ones(x.size, np.bool_) if self.needed is None else self.needed
        pi, pj, self._work = _pairs_with(x, y, self.motion.Lx, self.radius, needed, self.reach,
                                         self._work)
        self._pairs = (pi, pj)
        self.built_at = float(t_b)
        self.rebuilds += 1


class DisplacementList:
    """The pairs within ``reach`` of particles whose positions are integrated (not known in closed
    form), from a list within reach + skin rebuilt when some particle has moved too far.

    The list holds every pair closer than reach + skin (minimum image in both periodic directions)
    at the positions of its last build. While no particle has moved more than skin / 2 since then,
    no two particles have approached by more than skin, so a pair not listed is still at least reach
    apart (W = W' = 0): ``pairs(x, y)`` rebuilds at (x, y) only when the largest minimum-image
    displacement since the build exceeds ``threshold`` (skin / 2; larger only for checks, where it
    misses pairs). ``skin``: cm (default DEFAULT_SKIN * reach); Lx, Ly: periods (cm; Ly = inf: y not
    periodic); ``needed``: as in ``periodic_pairs``. ``pairs`` returns (pi, pj), int32, each
    unordered pair once, in runs of one pi (module doc); ``rebuilds`` counts the builds.
    """

    def __init__(self, reach, skin, Lx, Ly, needed=None, threshold=None):
        self.reach = float(reach)
        self.skin = DEFAULT_SKIN * self.reach if skin is None else float(skin)
        self.threshold = 0.5 * self.skin if threshold is None else float(threshold)
        self.Lx, self.Ly = float(Lx), float(Ly)
        self.needed = None if needed is None else np.asarray(needed, np.bool_)
        self.rebuilds = 0
        # Positions carry round-off (and the wrap): search a hair wider than reach + skin.
        self.radius = (self.reach + self.skin) * (1.0 + 1e-12)
        _check_periods(self.Lx, self.Ly, self.radius)
        self._built = None
        self._pairs = None
        self._work = np.empty(0, np.int32)

    def pairs(self, x, y):
        if (self._built is None or self._built[0].size != x.size
                or _largest_displacement(x, y, *self._built, self.Lx, self.Ly) > self.threshold):
            self.rebuild(x, y)
        return self._pairs

    def rebuild(self, x, y):
        """Build the list at the positions (x, y) (usually called by ``pairs``)."""
        needed = np.ones(x.size, np.bool_) if self.needed is None else self.needed
        pi, pj, self._work = _pairs_with(x, y, self.Lx, self.radius, needed, np.inf, self._work, self.Ly,
                                         canonical=False)
        self._pairs = (pi, pj)
        self._built = (np.array(x, dtype=float), np.array(y, dtype=float))
        self.rebuilds += 1


@njit(cache=True)
def _largest_displacement(x, y, x0, y0, Lx, Ly):
    """max_p |(x_p, y_p) - (x0_p, y0_p)| (cm), minimum image in each periodic direction."""
    largest = 0.0
    for p in range(x.size):
        ddx = _nearest(x[p] - x0[p], Lx)
        ddy = _nearest(y[p] - y0[p], Ly)
        largest = max(largest, ddx * ddx + ddy * ddy)
    return math.sqrt(largest)


# -------------------------------------------------------------------------------- right-hand sides
@njit(cache=True, inline="always")
def _nearest(d, L):
    """d shifted by the period L towards 0 when |d| > L / 2: the minimum image of an offset
    |d| < 3 L / 2 (of particles in the box, or at most L / 4 outside it). L = inf: d (not periodic)."""
    if d > 0.5 * L:
        d -= L
    elif d < -0.5 * L:
        d += L
    return d


@njit(cache=True, inline="always")
def _offset(x, y, i, j, Lx, Ly):
    """x_j - x_i and y_j - y_i, minimum images (periods Lx, Ly >= 2 x the reach; inf: none)."""
    return _nearest(x[j] - x[i], Lx), _nearest(y[j] - y[i], Ly)


@njit(cache=True, inline="always")
def _brookshaw_weight(kernel, r2, s2, c, inv_h):
    """K = 2 alpha V W'(r) / r = c f'(R) / R (R = r / h, c = 2 alpha V norm / h^2) of a pair at
    squared distance r2; exactly 0 unless 0 < r2 < s2 (the support, squared). Branch-free: a branch
    on the support mispredicts on about half of a list with a skin, and costs more than the sqrt
    and division it would skip."""
    R = math.sqrt(max(r2, 1e-300)) * inv_h
    return c * _slope(kernel, R) / R * ((0.0 < r2) & (r2 < s2))


@njit(cache=True)
def brookshaw_rhs(x, y, T, pi, pj, kernel, h, volume, alpha, Lx, evolving, out, Ly=np.inf):
    """out[k] = dT/dt of particle evolving[k] by Brookshaw's Laplacian at positions (x, y):

        dT_i/dt = sum_j K_ij (T_i - T_j),  K_ij = 2 alpha V W'(r_ij) / r_ij  (< 0: hot -> cold),

    as ``laplacians.brookshaw``; offsets by the minimum image, x with period Lx, y with period Ly
    (inf: not periodic). (pi, pj): each unordered pair once; pairs at r >= support add exactly
    nothing. T: every particle. Returns out.
    """
    acc = np.zeros(x.size)
    c = 2.0 * alpha * volume * kernel_norm(kernel, h) / (h * h)  # W'/r = norm f'(R) / (h^2 R)
    inv_h = 1.0 / h
    s2 = (SUPPORT_FACTORS[kernel] * h) ** 2
    # i's sum is kept in a register while pi stays the same (the lists are sorted by pi): a chain
    # of read-modify-writes of acc[i] would bind every pair to the previous one's store.
    current = pi[0] if pi.size else 0
    own = 0.0
    for k in range(pi.size):
        i = pi[k]
        j = pj[k]
        if i != current:
            acc[current] += own
            current = i
            own = 0.0
        ddx, ddy = _offset(x, y, i, j, Lx, Ly)
        term = _brookshaw_weight(kernel, ddx * ddx + ddy * ddy, s2, c, inv_h) * (T[i] - T[j])
        own += term
        acc[j] -= term
    if pi.size:
        acc[current] += own
    for k in range(evolving.size):
        out[k] = acc[evolving[k]]
    return out


@njit(cache=True)
def brookshaw_weights(x, y, pi, pj, kernel, h, volume, alpha, Lx, Ly):
    """(K, r2): ``brookshaw_rhs``'s weight K_ij (s^-1; 0 at r = 0 and from the support on) and the
    squared minimum-image distance (cm^2) of each listed pair, for measures off the hot path."""
    c = 2.0 * alpha * volume * kernel_norm(kernel, h) / (h * h)
    inv_h = 1.0 / h
    s2 = (SUPPORT_FACTORS[kernel] * h) ** 2
    K = np.empty(pi.size)
    r2 = np.empty(pi.size)
    for k in range(pi.size):
        ddx, ddy = _offset(x, y, pi[k], pj[k], Lx, Ly)
        r2[k] = ddx * ddx + ddy * ddy
        K[k] = _brookshaw_weight(kernel, r2[k], s2, c, inv_h)
    return K, r2


@njit(cache=True, inline="always")
def _moment_solve(M, q, L, s, z, beta):
    """beta[q] = M_q^-1 (0, 0, 1, 0, 1), M_q symmetric 5 x 5 from its upper triangle M[q, :15], by
    Cholesky of its Jacobi scaling (unit diagonal). False (beta[q] = 0) if a pivot falls below
    SMALLEST_PIVOT: singular, or nearly (every pivot bounds the scaled matrix's smallest eigenvalue
    from above)."""
    e = 0
    for a in range(5):
        for b in range(a, 5):
            L[b, a] = M[q, e]  # lower triangle of M_q
            e += 1
    for a in range(5):
        beta[q, a] = 0.0
        if not L[a, a] > 0.0:
            return False
        s[a] = 1.0 / math.sqrt(L[a, a])
    for a in range(5):
        for b in range(a + 1):
            v = L[a, b] * s[a] * s[b]
            for c in range(b):
                v -= L[a, c] * L[b, c]
            if a == b:
                if not v > SMALLEST_PIVOT:
                    return False
                L[a, a] = math.sqrt(v)
            else:
                L[a, b] = v / L[b, b]
    for a in range(5):  # L z = S e
        v = s[a] if (a == 2 or a == 4) else 0.0
        for c in range(a):
            v -= L[a, c] * z[c]
        z[a] = v / L[a, a]
    for a in range(4, -1, -1):  # L^T w = z, beta = S w
        v = z[a]
        for c in range(a + 1, 5):
            v -= L[c, a] * z[c]
        z[a] = v / L[a, a]
    for a in range(5):
        beta[q, a] = s[a] * z[a]
    return True


@njit(cache=True)
def _pair_moments(x, y, pi, pj, kernel, h, volume, Lx, Ly, slot, ne):
    """The consistent Laplacian's moment matrices at positions (x, y): M[q, :15] the upper triangle
    of M_q = sum_j V W_qj P P^T of the particle in slot q (slot[p] < ne; the others write to the
    spare row ne), and the pairs inside the support with a slotted particle: (ci, cj, ca, cb, cw,
    count), their particles, offsets xi = (x_j - x_i) / h and V W.

    M_i's 15 entries are 12 moments sum_j V W a^p b^q (p + q = 2, 3, 4; (a, b) = xi_ij); seen from
    j the offset is -xi, so the odd (third-order) moments change sign.
    """
    inv_h = 1.0 / h
    s2 = (SUPPORT_FACTORS[kernel] * h) ** 2
    norm = volume * kernel_norm(kernel, h)
    ci = np.empty(pi.size, np.int64)
    cj = np.empty(pi.size, np.int64)
    ca = np.empty(pi.size)
    cb = np.empty(pi.size)
    cw = np.empty(pi.size)
    mom = np.zeros((ne + 1, 12))  # a2 ab b2 | a3 a2b ab2 b3 | a4 a3b a2b2 ab3 b4 ; row ne: held
    n_in = 0
    for k in range(pi.size):
        i = pi[k]
        j = pj[k]
        ddx, ddy = _offset(x, y, i, j, Lx, Ly)
        r2 = ddx * ddx + ddy * ddy
        if r2 < s2 and (slot[i] < ne or slot[j] < ne):
            a = ddx * inv_h
            b = ddy * inv_h
            wk = norm * _shape(kernel, math.sqrt(r2) * inv_h)
            si = slot[i]
            sj = slot[j]
            ci[n_in] = i
            cj[n_in] = j
            ca[n_in] = a
            cb[n_in] = b
            cw[n_in] = wk
            n_in += 1
            aa = wk * a * a
            ab = wk * a * b
            bb = wk * b * b
            m = mom[si]
            n = mom[sj]
            m[0] += aa
            n[0] += aa
            m[1] += ab
            n[1] += ab
            m[2] += bb
            n[2] += bb
            t = aa * a
            m[3] += t
            n[3] -= t
            t = aa * b
            m[4] += t
            n[4] -= t
            t = bb * a
            m[5] += t
            n[5] -= t
            t = bb * b
            m[6] += t
            n[6] -= t
            t = aa * a * a
            m[7] += t
            n[7] += t
            t = aa * a * b
            m[8] += t
            n[8] += t
            t = aa * b * b
            m[9] += t
            n[9] += t
            t = bb * a * b
            m[10] += t
            n[10] += t
            t = bb * b * b
            m[11] += t
            n[11] += t
    M = np.empty((ne, 15))
    for q in range(ne):  # upper triangle of M_q = sum w P P^T, P = (a, b, a^2/2, ab, b^2/2)
        m = mom[q]
        M[q, 0] = m[0]
        M[q, 1] = m[1]
        M[q, 2] = 0.5 * m[3]
        M[q, 3] = m[4]
        M[q, 4] = 0.5 * m[5]
        M[q, 5] = m[2]
        M[q, 6] = 0.5 * m[4]
        M[q, 7] = m[5]
        M[q, 8] = 0.5 * m[6]
        M[q, 9] = 0.25 * m[7]
        M[q, 10] = 0.5 * m[8]
        M[q, 11] = 0.25 * m[9]
        M[q, 12] = m[9]
        M[q, 13] = 0.5 * m[10]
        M[q, 14] = 0.25 * m[11]
    return ci, cj, ca, cb, cw, n_in, M


@njit(cache=True)
def _slots(n, evolving):
    """slot[p] = k for particle p = evolving[k], evolving.size for the others (held)."""
    slot = np.full(n, evolving.size, np.int64)
    for k in range(evolving.size):
        slot[evolving[k]] = k
    return slot


@njit(cache=True)
def moment_matrices(x, y, pi, pj, kernel, h, volume, Lx, evolving, Ly=np.inf):
    """The moment matrices ``consistent_rhs`` inverts, one per evolving particle: (ne, 15), each
    row the upper triangle of the symmetric 5 x 5 M_q, row by row (dimensionless: offsets in h)."""
    return _pair_moments(x, y, pi, pj, kernel, h, volume, Lx, Ly, _slots(x.size, evolving),
                         evolving.size)[6]


@njit(cache=True)
def consistent_rhs(x, y, T, pi, pj, kernel, h, volume, alpha, Lx, evolving, out, Ly=np.inf):
    """out[k] = dT/dt of particle evolving[k] by the consistent Laplacian at positions (x, y)
    (``consistent.py``): with xi_ij = (x_j - x_i) / h (minimum images) and
    P = (xi_x, xi_y, xi_x^2/2, xi_x xi_y, xi_y^2/2), M_i = sum_j V W_ij P P^T over i's neighbours at
    these positions (``moment_matrices``), beta_i = M_i^-1 (0, 0, 1, 0, 1) and

        dT_i/dt = alpha sum_j a_ij (T_j - T_i),  a_ij = V W_ij (beta_i . P(xi_ij)) / h^2.

    Exact on quadratics where M_i is invertible. Arguments as ``brookshaw_rhs``. Returns the number
    of evolving particles whose moment matrix is singular (their out is NaN); 0 when all is well.
    """
    ne = evolving.size
    slot = _slots(x.size, evolving)  # held particles write to the spare row ne
    inv_h = 1.0 / h
    # The pairs inside the support with an evolving particle, with their offsets and V W.
    ci, cj, ca, cb, cw, n_in, M = _pair_moments(x, y, pi, pj, kernel, h, volume, Lx, Ly, slot, ne)
    beta = np.zeros((ne + 1, 5))
    L = np.empty((5, 5))
    sc = np.empty(5)
    z = np.empty(5)
    bad = 0
    ok = np.ones(ne, np.bool_)
    for q in range(ne):
        if not _moment_solve(M, q, L, sc, z, beta):
            bad += 1
            ok[q] = False
    acc = np.zeros(ne + 1)
    for e in range(n_in):
        i = ci[e]
        j = cj[e]
        si = slot[i]
        sj = slot[j]
        a = ca[e]
        b = cb[e]
        p2 = 0.5 * a * a
        p3 = a * b
        p4 = 0.5 * b * b
        quad_i = beta[si, 2] * p2 + beta[si, 3] * p3 + beta[si, 4] * p4
        lin_i = beta[si, 0] * a + beta[si, 1] * b
        quad_j = beta[sj, 2] * p2 + beta[sj, 3] * p3 + beta[sj, 4] * p4
        lin_j = beta[sj, 0] * a + beta[sj, 1] * b
        wd = cw[e] * (T[j] - T[i])
        acc[si] += wd * (quad_i + lin_i)  # P(xi) from i
        acc[sj] -= wd * (quad_j - lin_j)  # P(-xi) from j, and T_i - T_j
    scale = alpha * inv_h * inv_h
    for q in range(ne):
        out[q] = scale * acc[q] if ok[q] else np.nan
    return bad


@njit(cache=True)
def sheared_rows_rhs(T, shift, dx, kernel, h, volume, alpha, first, last, consistent, out):
    """dT/dt of the rows ``first`` .. ``last`` of a lattice whose rows move rigidly (particle i of
    row r at x = i dx + shift[r], y = r dx, periodic in x with nx = T.shape[1] columns): every
    particle of a row sees its neighbours at the same offsets, so the pair weights are computed
    once per row, as ``brookshaw_rhs`` or ``consistent_rhs`` (``consistent``) would for each of its
    particles, and applied as a stencil along the row. T: (rows, nx), every particle (held ones at
    their value); out: (last - first + 1, nx). Returns the number of rows whose moment matrix is
    singular (their out is NaN). Needs nx dx >= 3 x the support, as the cell list does."""
    rows, nx = T.shape
    Lx = nx * dx
    reach = SUPPORT_FACTORS[kernel] * h
    s2 = reach * reach
    span = int(reach / dx) + 1
    inv_h = 1.0 / h
    norm = kernel_norm(kernel, h)
    brook = 2.0 * alpha * volume * norm / (h * h)  # K = 2 alpha V W'(r) / r = brook f'(R) / R
    cap = (2 * span + 1) * (2 * span + 3)
    row_of = np.empty(cap, np.int64)
    column = np.empty(cap, np.int64)
    weight = np.empty(cap)
    P = np.empty((cap, 5))
    M = np.zeros((1, 15))
    L = np.empty((5, 5))
    scale = np.empty(5)
    z = np.empty(5)
    beta = np.empty((1, 5))
    bad = 0
    for r in range(first, last + 1):
        count = 0
        for other in range(max(0, r - span), min(rows, r + span + 1)):
            dy = (other - r) * dx
            d = shift[other] - shift[r]
            d -= Lx * math.floor(d / Lx + 0.5)  # the relative shift, minimum image
            for c in range(int(math.ceil((-reach - d) / dx)), int(math.floor((reach - d) / dx)) + 1):
                ddx = c * dx + d
                rr = ddx * ddx + dy * dy
                if 0.0 < rr < s2:
                    R = math.sqrt(rr) * inv_h
                    row_of[count] = other
                    column[count] = c
                    if consistent:
                        a = ddx * inv_h
                        b = dy * inv_h
                        weight[count] = volume * norm * _shape(kernel, R)
                        P[count, 0], P[count, 1] = a, b
                        P[count, 2], P[count, 3], P[count, 4] = 0.5 * a * a, a * b, 0.5 * b * b
                    else:
                        weight[count] = brook * _slope(kernel, R) / R
                    count += 1
        if consistent:  # the row's moment matrix, then K = -alpha a (the pair form above)
            M[0, :] = 0.0
            for k in range(count):
                e = 0
                for p in range(5):
                    for q in range(p, 5):
                        M[0, e] += weight[k] * P[k, p] * P[k, q]
                        e += 1
            if not _moment_solve(M, 0, L, scale, z, beta):
                bad += 1
                out[r - first, :] = np.nan
                continue
            for k in range(count):
                dot = 0.0
                for p in range(5):
                    dot += beta[0, p] * P[k, p]
                weight[k] = -alpha * weight[k] * dot * inv_h * inv_h
        # sum_k w_k (T_i - T_k) = (sum_k w_k) T_i - sum_k w_k T_k, one stencil entry along the
        # whole row at a time, its wrap split off (no modulo in the loop).
        row = out[r - first]
        total = 0.0
        for k in range(count):
            total += weight[k]
        for i in range(nx):
            row[i] = total * T[r, i]
        for k in range(count):
            w = weight[k]
            source = T[row_of[k]]
            base = column[k] % nx
            for i in range(nx - base):
                row[i] -= w * source[i + base]
            for i in range(nx - base, nx):
                row[i] -= w * source[i + base - nx]
    return bad


RHS = {"brookshaw": brookshaw_rhs, "consistent": consistent_rhs}


class SingularMoments(ArithmeticError):
    """Some evolving particle's neighbours cannot fix a quadratic at the current positions (at
    time ``t``, s)."""

    def __init__(self, message, t=math.nan):
        super().__init__(message)
        self.t = t


# ------------------------------------------------------------------------------------- composition
class PairHeat:
    """What ``MovingHeat`` and ``FlowHeat`` share: the Laplacian ``laplacian`` ("brookshaw" or
    "consistent") with its kernel, h (cm), volume (cm^2) and alpha (cm^2 s-1) in a box of periods
    Lx, Ly (cm; inf: not periodic), applied to a neighbour list's pairs by ``heat``."""

    def __init__(self, laplacian, kernel, h, volume, alpha, Lx, Ly):
        self.laplacian = laplacian
        self.flag = KERNEL_FLAGS[kernel]
        self.h, self.volume, self.alpha = float(h), float(volume), float(alpha)
        self.Lx, self.Ly = float(Lx), float(Ly)
        self.reach = SUPPORT_FACTORS[self.flag] * self.h
        self._rhs = RHS[laplacian]

    def heat(self, x, y, T, pairs, evolving, out, t):
        """out = dT/dt of the ``evolving`` particles at positions (x, y), T of every particle;
        raises ``SingularMoments`` if a moment matrix is singular (``t``, s: for its message)."""
        bad = self._rhs(x, y, T, *pairs, self.flag, self.h, self.volume, self.alpha, self.Lx,
                        evolving, out, self.Ly)
        if self.laplacian == "consistent" and bad:
            raise SingularMoments(f"{bad} evolving particles have a singular moment matrix at t = {t:g} s", t)
        return out


class MovingHeat(PairHeat):
    """dT/dt of the evolving particles at time t, for an explicit integrator: ``f(t, u, out)``.

    u: the evolving particles' temperatures (in the order of ``evolving``); out: same length,
    overwritten with dT/dt. Each call puts the particles at their positions of time t (so every
    Runge-Kutta stage uses its own), takes the Verlet list's pairs valid at t, fills the full
    temperature array (held particles at ``held_temperature``'s entries) and calls the Laplacian.

    ``held_temperature``: one entry per particle; the held ones' entries are used, the evolving
    ones' ignored. ``laplacian``: "brookshaw" or "consistent". ``verlet``: a ``VerletList`` to use
    (default: one over ``motion`` with reach = the support and ``skin``, needed = the evolving).
    Raises ``SingularMoments`` if the consistent Laplacian meets a singular moment matrix.
    """

    def __init__(self, motion, evolving, held_temperature, laplacian="brookshaw",
                 kernel="cubic_spline", h=1.0, volume=1.0, alpha=1.0, skin=None, verlet=None):
        super().__init__(laplacian, kernel, h, volume, alpha, motion.Lx, np.inf)
        self.motion = motion
        self.evolving = np.ascontiguousarray(evolving, np.int64)
        self.T = np.array(held_temperature, dtype=float)
        if verlet is None:
            needed = np.zeros(motion.x0.size, np.bool_)
            needed[self.evolving] = True
            verlet = VerletList(motion, self.reach, skin, needed)
        self.verlet = verlet
        self.x = np.empty_like(motion.x0)
        self.y = np.ascontiguousarray(motion.y0, float)

    def __call__(self, t, u, out):
        self.motion.x_into(t, self.x)
        self.T[self.evolving] = u
        return self.heat(self.x, self.y, self.T, self.verlet.pairs(t), self.evolving, out, t)


class FlowHeat(PairHeat):
    """Heat carried by the Taylor-Green flow (``taylor_green``) in the periodic box [0, L)^2, for
    an explicit integrator: ``f(t, state, out)`` with the particles' positions among the unknowns.

    state = [T (n), x (n), y (n)] concatenated (``split``; x, y in cm, carried past the box as the
    integrator likes); out = [dT/dt at the state's positions, u(x, y), v(x, y)]. Every particle
    evolves (none held). The pairs come from a ``DisplacementList`` (reach = the support, ``skin``
    cm, default DEFAULT_SKIN * reach), which follows the positions the stages bring. Other
    arguments as ``MovingHeat``'s; U0: cm s-1. Raises ``SingularMoments`` as ``MovingHeat``.
    """

    def __init__(self, laplacian, kernel, h, volume, alpha, L, U0, n_particles, skin=None):
        super().__init__(laplacian, kernel, h, volume, alpha, L, L)
        self.U0 = float(U0)
        self.n = int(n_particles)
        self.neighbours = DisplacementList(self.reach, skin, L, L)
        self.x = np.empty(self.n)  # the stage's positions, wrapped into the box
        self.y = np.empty(self.n)
        self.everyone = np.arange(self.n)

    def split(self, state):
        """(T, x, y): views of a state (or of a right-hand side: dT/dt, u, v)."""
        n = self.n
        return state[:n], state[n:2 * n], state[2 * n:]

    def __call__(self, t, state, out):
        T, x, y = self.split(state)
        dT, u, v = self.split(out)
        wrap_into(x, self.Lx, self.x)
        wrap_into(y, self.Ly, self.y)
        self.heat(self.x, self.y, T, self.neighbours.pairs(self.x, self.y), self.everyone, dT, t)
        taylor_green(self.x, self.y, self.U0, self.Lx, u, v)
        return out


class ShearedRowsHeat:
    """dT/dt of the evolving particles at time t, as ``MovingHeat``'s, for particles on lattice
    rows that move rigidly (a shear flow's: ``ShearMotion`` with one velocity per row, particles
    numbered row by row, ``nx`` to a row): ``sheared_rows_rhs``, the weights once per row, no
    neighbour list. The ``evolving`` particles must be whole consecutive rows."""

    def __init__(self, motion, nx, evolving, held_temperature, laplacian="brookshaw",
                 kernel="cubic_spline", h=1.0, volume=1.0, alpha=1.0):
        self.T = np.array(held_temperature, dtype=float).reshape(-1, nx)
        self.u = np.ascontiguousarray(motion.u[::nx], float)
        self.dx = float(motion.Lx / nx)
        self.first, self.last = int(evolving[0]) // nx, int(evolving[-1]) // nx
        if not np.array_equal(evolving, np.arange(self.first * nx, (self.last + 1) * nx)):
            raise ValueError("the evolving particles are not whole consecutive rows")
        self.laplacian = laplacian
        self.flag = KERNEL_FLAGS[kernel]
        self.h, self.volume, self.alpha = float(h), float(volume), float(alpha)
        self.out = np.empty((self.last - self.first + 1, nx))
        if motion.Lx < 3.0 * SUPPORT_FACTORS[self.flag] * self.h:
            raise ValueError(f"Lx = {motion.Lx} < 3 x the support {SUPPORT_FACTORS[self.flag] * self.h}")

    def __call__(self, t, u, out):
        self.T[self.first:self.last + 1] = u.reshape(self.out.shape)
        bad = sheared_rows_rhs(self.T, self.u * t, self.dx, self.flag, self.h, self.volume, self.alpha,
                               self.first, self.last, self.laplacian == "consistent", self.out)
        if bad:
            raise SingularMoments(f"{bad} evolving rows have a singular moment matrix at t = {t:g} s", t)
        out[:] = self.out.ravel()
        return out


# ------------------------------------------------------------------------------------- disorder
@dataclass(frozen=True)
class Disorder:
    """How far particles are from a lattice, three ways (dimensionless).

    spacing_ratio: the largest nearest-neighbour spacing over the smallest (1 on a lattice);
    condition: the largest 2-norm condition number of the consistent Laplacian's Jacobi-scaled
    (unit-diagonal) moment matrices, those ``consistent_rhs`` factorises;
    brookshaw_error: max_i |L_i - 4| / 4, L_i Brookshaw's Laplacian of |r - r_i|^2 about particle
    i (exactly 4): the disorder's own error, |S - 1| on a lattice (``lattice_factor``).
    """

    spacing_ratio: float
    condition: float
    brookshaw_error: float


def disorder(x, y, L, kernel, h, volume):
    """The ``Disorder`` of particles at (x, y) (cm) in the periodic box [0, L)^2, for ``kernel``
    with smoothing length h (cm) and particle volume (cm^2). Not hot: numpy and scipy."""
    x, y = (wrap_into(np.ascontiguousarray(v, float), L, np.empty(len(v))) for v in (x, y))
    flag = KERNEL_FLAGS[kernel]
    spacing = cKDTree(np.c_[x, y], boxsize=(L, L)).query(np.c_[x, y], k=2)[0][:, 1]
    pi, pj = periodic_pairs(x, y, L, SUPPORT_FACTORS[flag] * h, Ly=L)
    upper = moment_matrices(x, y, pi, pj, flag, h, volume, L, np.arange(x.size), L)
    M = np.empty((x.size, 5, 5))
    rows, columns = np.triu_indices(5)
    M[:, rows, columns] = upper
    M[:, columns, rows] = upper
    diagonal = np.diagonal(M, axis1=1, axis2=2)
    fits = (diagonal > 0.0).all(axis=1)  # a zero moment (collinear neighbours): singular
    scale = 1.0 / np.sqrt(diagonal[fits])
    condition = np.full(x.size, np.inf)
    condition[fits] = np.linalg.cond(scale[:, :, None] * M[fits] * scale[:, None, :])
    K, r2 = brookshaw_weights(x, y, pi, pj, flag, h, volume, 1.0, L, L)
    # About i, T_i - T_j = -r_ij^2, and the same about j: each pair adds -K r^2 to both.
    lap = np.bincount(pi, -K * r2, x.size) + np.bincount(pj, -K * r2, x.size)
    return Disorder(spacing_ratio=float(spacing.max() / spacing.min()),
                    condition=float(condition.max()),
                    brookshaw_error=float(np.abs(lap - 4.0).max() / 4.0))
