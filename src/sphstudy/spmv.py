"""The fast product f = A u + b for a fixed operator: one shared stencil plus a CSR remainder.

On a lattice most interior rows of A hold the same weights at the same index offsets. The stencil
is applied over the whole span of rows from the first to the last such row, offset by offset
(contiguous loads that vectorise, no index arrays); the rows that do not share it (near walls, or
every row of an irregular layout) are then overwritten through CSR. ``plan(A)`` finds the split
once per case; ``apply`` is the hot loop.
"""
import numpy as np
from numba import njit

# Rows join the stencil when their offsets match and every weight agrees with the stencil's to
# this fraction of the largest weight: the diagonal sums the same terms in another order per row.
_SAME_WEIGHT = 1e-13
# The stencil loop takes offsets four at a time (fewer passes over the output); pad with zeros.
_UNROLL = 4


def plan(A):
    """Split CSR matrix A (sorted indices) into a tuple for ``apply``:
    (first, last, offsets, weights, rows, indptr, indices, data). For first <= i < last the stencil
    gives sum_o weights[o] u[i + offsets[o]]; the listed ``rows`` are then recomputed from CSR."""
    n = A.shape[0]
    counts = np.diff(A.indptr)
    in_stencil = np.zeros(n, bool)
    offsets, weights = np.zeros(0, np.int64), np.zeros(0)
    if n and counts.max() > 0:
        ref = int(np.argmax(counts))  # a row with the most entries: far from every wall
        lo, hi = A.indptr[ref], A.indptr[ref + 1]
        offsets = A.indices[lo:hi].astype(np.int64) - ref
        weights = A.data[lo:hi].copy()
        tolerance = _SAME_WEIGHT * np.abs(weights).max()
        for i in np.flatnonzero(counts == offsets.size):
            lo, hi = A.indptr[i], A.indptr[i + 1]
            in_stencil[i] = (np.array_equal(A.indices[lo:hi] - i, offsets)
                             and np.abs(A.data[lo:hi] - weights).max() <= tolerance)
    members = np.flatnonzero(in_stencil)
    first, last = (int(members[0]), int(members[-1]) + 1) if members.size else (0, 0)
    pad = (-offsets.size) % _UNROLL
    offsets = np.concatenate([offsets, np.zeros(pad, np.int64)])
    weights = np.concatenate([weights, np.zeros(pad)])
    rows = np.flatnonzero(~in_stencil)
    rest = A[rows]
    return (first, last, offsets, weights, rows.astype(np.int64), rest.indptr.astype(np.int64),
            rest.indices.astype(np.int64), rest.data.copy())


@njit(cache=True, fastmath={"contract"})  # FMA only: no assumptions on NaN / inf
def apply(plan, b, u, out):
    """out = A u + b for the split ``plan`` of A (see ``plan``)."""
    first, last, offsets, weights, rows, indptr, indices, data = plan
    m = last - first
    target = out[first:last]
    target[:] = b[first:last]
    for o in range(0, offsets.size, 4):
        w0, w1, w2, w3 = weights[o], weights[o + 1], weights[o + 2], weights[o + 3]
        s0 = u[first + offsets[o]: first + offsets[o] + m]
        s1 = u[first + offsets[o + 1]: first + offsets[o + 1] + m]
        s2 = u[first + offsets[o + 2]: first + offsets[o + 2] + m]
        s3 = u[first + offsets[o + 3]: first + offsets[o + 3] + m]
        for i in range(m):
            target[i] += w0 * s0[i] + w1 * s1[i] + w2 * s2[i] + w3 * s3[i]
    for r in range(rows.size):
        s = b[rows[r]]
        for k in range(indptr[r], indptr[r + 1]):
            s += data[k] * u[indices[k]]
        out[rows[r]] = s
