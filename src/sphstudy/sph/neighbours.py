"""O(N) fixed-radius neighbour search on a cell list (numba).

Particles never move, so the search runs once per case, when the operator is assembled.
"""
import numpy as np
from numba import njit

from ..common import jit_cache  # noqa: F401  (first: sets numba's cache folder before any @njit)


@njit(cache=True)
def bin_points(px, py, x0, y0, cell_x, cell_y, ncx, ncy):
    """Counting sort of points into ncx x ncy cells of cell_x by cell_y from (x0, y0): (order,
    start) with cell c = cy ncx + cx holding order[start[c]:start[c + 1]]."""
    n = px.size
    cell_of = np.empty(n, np.int64)
    start = np.zeros(ncx * ncy + 1, np.int64)
    for p in range(n):
        cx = min(int((px[p] - x0) / cell_x), ncx - 1)
        cy = min(int((py[p] - y0) / cell_y), ncy - 1)
        cell_of[p] = cy * ncx + cx
        start[cell_of[p] + 1] += 1
    for c in range(ncx * ncy):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(n, np.int64)
    for p in range(n):
        order[fill[cell_of[p]]] = p
        fill[cell_of[p]] += 1
    return order, start


@njit(cache=True)
def _search(qx, qy, px, py, reach, x0, y0, ncx, ncy, order, start, count_only, qi, pj):
    """Visit the 3 x 3 cells around each query point; count or record pairs with 0 < r < reach."""
    r2max = reach * reach
    k = 0
    for q in range(qx.size):
        cx = min(int((qx[q] - x0) / reach), ncx - 1)
        cy = min(int((qy[q] - y0) / reach), ncy - 1)
        for yy in range(max(cy - 1, 0), min(cy + 2, ncy)):
            for xx in range(max(cx - 1, 0), min(cx + 2, ncx)):
                c = yy * ncx + xx
                for s in range(start[c], start[c + 1]):
                    p = order[s]
                    ddx = qx[q] - px[p]
                    ddy = qy[q] - py[p]
                    r2 = ddx * ddx + ddy * ddy
                    if 0.0 < r2 < r2max:
                        if not count_only:
                            qi[k] = q
                            pj[k] = p
                        k += 1
    return k


def pairs_within(qx, qy, px, py, reach):
    """All pairs (q, p) with 0 < |x_q - x_p| < reach, as index arrays (q ascending).

    The query points must lie inside the bounding box of the candidate points.
    """
    x0, y0 = px.min(), py.min()
    ncx = max(1, int(np.ceil((px.max() - x0) / reach)))
    ncy = max(1, int(np.ceil((py.max() - y0) / reach)))
    order, start = bin_points(px, py, x0, y0, reach, reach, ncx, ncy)
    unused = np.zeros(0, np.int64)
    total = _search(qx, qy, px, py, reach, x0, y0, ncx, ncy, order, start, True, unused, unused)
    qi = np.empty(total, np.int64)
    pj = np.empty(total, np.int64)
    _search(qx, qy, px, py, reach, x0, y0, ncx, ncy, order, start, False, qi, pj)
    return qi, pj


def warm_up():
    """Load (or compile) the search's loops on a tiny input, so that timing a build excludes it."""
    points = np.array([0.0, 1.0])
    pairs_within(points, points, points, points, 1.5)
