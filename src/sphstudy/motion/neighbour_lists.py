"""Neighbour lists of moving particles: the periodic cell list (``periodic_pairs``) and the
displacement list (``DisplacementList``), which any motion can use: it needs no bound from the flow.

Displacement list. While no particle has moved more than skin / 2 since the build, no pair has
approached by more than skin, so the list (within reach + skin at the build) still holds every pair
within reach; it is rebuilt at the current positions when some particle has moved farther. It
serves positions in closed form (``heat.MovingHeat``: a motion that is not rigid rows) and
integrated ones (``heat.FlowHeat``: the cellular flow) alike. Default skin: 0.4 reach
(``DEFAULT_SKIN``; the trade-off of list length against rebuilds is measured by
benchmarks/moving_step.py for the channel and benchmarks/periodic_step.py for the cellular flow).

Conventions of the pair arrays: each unordered pair once (int32): ``periodic_pairs`` gives
pi[k] < pj[k], sorted by (pi, pj); the displacement list gives runs of one pi in no particular
order (the right-hand sides need no more, and the sort costs as much as the search).
"""
import math

import numpy as np
from numba import njit

from ..common import jit_cache  # noqa: F401  (first: sets numba's cache folder before any @njit)
from ..sph.neighbours import bin_points
from .flows import nearest_image, wrap_into

DEFAULT_SKIN = 0.4  # skin / reach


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
def _cell_pairs(x, y, Lx, Ly, radius, needed, canonical, work):
    """Every unordered pair closer than ``radius`` (minimum image in x, and in y if Ly is finite)
    with a needed particle, as (pi, pj) int32.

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
        y0, y1 = np.inf, -np.inf  # a loop: an array's min() and max() compile numpy's NaN handling
        for p in range(n):
            y0, y1 = min(y0, yw[p]), max(y1, yw[p])
        wy = radius / m
        ncy = max(1, int(math.ceil((y1 - y0) / wy)))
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
                    ddx = nearest_image(xq - xs[t], Lx)
                    ddy = nearest_image(yq - ys[t], Ly)
                    work[k] = order[t]
                    # One conversion of the conditions' conjunction: a product of booleans compiles
                    # to a loop half as fast.
                    k += np.int64((ddx * ddx + ddy * ddy < r2max) & (kq | keep[t]))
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


def periodic_pairs(x, y, Lx, radius, needed=None, Ly=np.inf):
    """(pi, pj): every unordered pair with minimum-image distance < radius, pi < pj (int32, sorted
    by (pi, pj)); x periodic with period Lx, y with period Ly (inf: not periodic). Periodic
    coordinates may lie outside [0, L) (they are wrapped). Only pairs (``needed``: bool per
    particle) with at least one needed particle. Lx (and a finite Ly) >= 3 radius."""
    if needed is None:
        needed = np.ones(x.size, np.bool_)
    return _pairs_with(x, y, Lx, radius, needed, np.empty(0, np.int32), Ly)[:2]


def _pairs_with(x, y, Lx, radius, needed, work, Ly=np.inf, canonical=True):
    """``periodic_pairs`` with a scratch buffer: (pi, pj, work), work grown if it was too short;
    ``canonical`` as ``_cell_pairs``'s."""
    _check_periods(Lx, Ly, radius)
    args = (np.ascontiguousarray(x, float), np.ascontiguousarray(y, float), float(Lx), float(Ly),
            float(radius), np.ascontiguousarray(needed, np.bool_), bool(canonical))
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


class DisplacementList:
    """The pairs within ``reach`` of moving particles, whatever moves them (integrated positions or
    a closed form), from a list within reach + skin rebuilt when some particle has moved too far.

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
        pi, pj, self._work = _pairs_with(x, y, self.Lx, self.radius, needed, self._work, self.Ly,
                                         canonical=False)
        self._pairs = (pi, pj)
        self._built = (np.array(x, dtype=float), np.array(y, dtype=float))
        self.rebuilds += 1


@njit(cache=True)
def _largest_displacement(x, y, x0, y0, Lx, Ly):
    """max_p |(x_p, y_p) - (x0_p, y0_p)| (cm), minimum image in each periodic direction."""
    largest = 0.0
    for p in range(x.size):
        ddx = nearest_image(x[p] - x0[p], Lx)
        ddy = nearest_image(y[p] - y0[p], Ly)
        largest = max(largest, ddx * ddx + ddy * ddy)
    return math.sqrt(largest)
