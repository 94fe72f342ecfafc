"""The fast product f = A u + b for a fixed operator: one shared stencil plus a sparse correction.

On a lattice most rows of A hold the same weights at the same index offsets: the stencil S. It is
applied to a span of rows offset by offset (contiguous loads that vectorise, no index arrays),
reading only columns inside the matrix. What S gets wrong near the walls (offsets that wrap around
a lattice row, weights changed by edge particles and ghosts) is the small sparse correction
C = A - S, added through CSR over the rows that need it. For an irregular layout no stencil pays,
the span is empty and C = A. ``plan(A)`` finds the split once per case; ``apply`` is the hot loop.
Large products are cut into blocks of rows that numba shares among its threads (``--threads``);
the plan says which, so that a small case never compiles the threaded loop.
"""
from typing import NamedTuple

import numpy as np
import scipy.sparse as sp
from numba import get_num_threads, njit, prange

from ..common import jit_cache  # noqa: F401  (first: sets numba's cache folder before any @njit)

# Correction entries smaller than this fraction of the largest stencil weight are dropped: a
# diagonal sums the same terms in another order per row, so it differs from the stencil's in round-off.
_SAME_WEIGHT = 1e-13
# Costs in units of one CSR nonzero (benchmarks/stepping.py's jittered rows): one stencil term, and
# the fixed cost of one offset's pass per product (slicing, the matrix ends).
_STENCIL_TERM_COST = 0.1
_PASS_COST = 10.0
# The stencil loop takes offsets eight at a time: fewer passes over the output.
_UNROLL = 8
# From this many rows on, the product is cut into blocks shared among numba's threads; below it a
# fork/join costs more than it saves. Blocks hold at most _BLOCK_ROWS rows, and there are a power of
# two of them, so that 2, 4, 8 ... threads get equal shares.
_THREADED_ROWS = 20_000
_BLOCK_ROWS = 8192


def _best_span(gain):
    """The rows [first, last) whose gains sum highest (maximum subarray), and that sum."""
    total = np.concatenate([[0.0], np.cumsum(gain)])
    lowest = np.minimum.accumulate(total)
    last = int(np.argmax(total - lowest))
    first = int(np.argmin(total[: last + 1]))
    return first, last, total[last] - total[first]


class Plan(NamedTuple):
    """A split into stencil and correction (numba takes it as one argument). For first <= i < last
    the stencil adds sum_o weights[o] u[i + offsets[o]] over the offsets with 0 <= i + offsets[o]
    < N (offsets padded to a multiple of _UNROLL); the CSR matrix (indptr, indices, data) then adds
    the correction to the listed ``rows``. ``blocks``: None for a product on the calling thread,
    else the number of blocks of rows shared among numba's threads (a different numba type: each
    case compiles only the loop it runs)."""

    first: int
    last: int
    offsets: np.ndarray  # int64
    weights: np.ndarray
    rows: np.ndarray  # uint64
    indptr: np.ndarray  # uint64
    indices: np.ndarray  # uint32
    data: np.ndarray
    blocks: int | None


def plan(A):
    """Split CSR matrix A (sorted indices) into the ``Plan`` for ``apply``."""
    # Start numba's threading layer before any product runs: a cached function that calls the
    # parallel one does not start it when loaded from the cache, and crashes (numba #8578, #9938).
    get_num_threads()
    n = A.shape[0]
    counts = np.diff(A.indptr)
    first, last, offsets, weights, rest = 0, 0, np.zeros(0, np.int64), np.zeros(0), A
    if n and counts.max() > 0:
        ref = int(np.argmax(counts))  # a row with the most entries: far from every wall
        lo, hi = A.indptr[ref], A.indptr[ref + 1]
        shared = A.indices[lo:hi].astype(np.int64) - ref
        stencil = sp.diags([np.full(n - abs(o), w) for o, w in zip(shared, A.data[lo:hi])], shared,
                           shape=(n, n), format="csr")
        miss = (A - stencil).tocsr()
        miss.data[np.abs(miss.data) <= _SAME_WEIGHT * np.abs(A.data[lo:hi]).max()] = 0
        miss.eliminate_zeros()
        # A row in the span saves its sparse terms but for its correction, and pays for the stencil.
        span_first, span_last, gain = _best_span(
            counts - np.diff(miss.indptr) - _STENCIL_TERM_COST * shared.size)
        if gain > _PASS_COST * shared.size:
            first, last, offsets, weights = span_first, span_last, shared, A.data[lo:hi].copy()
            rest = sp.vstack([A[:first], miss[first:last], A[last:]], format="csr")
    # Offsets stay ascending, so each group of eight reads inside the matrix on one range of rows;
    # the padding repeats the last offset with weight zero to keep that range.
    pad = (-offsets.size) % _UNROLL
    offsets = np.concatenate([offsets, np.full(pad, offsets[-1] if offsets.size else 0)])
    weights = np.concatenate([weights, np.zeros(pad)])
    rows = np.flatnonzero(np.diff(rest.indptr))
    rest = rest[rows]
    rest.sort_indices()
    blocks = None
    if n >= _THREADED_ROWS:
        blocks = 1
        while blocks * _BLOCK_ROWS < n:
            blocks *= 2
    # Unsigned indices: numba then emits no negative-index wraparound in the gathers.
    return Plan(first, last, offsets, weights, rows.astype(np.uint64), rest.indptr.astype(np.uint64),
                rest.indices.astype(np.uint32), rest.data.copy(), blocks)


@njit(cache=True, fastmath={"contract"})  # FMA only: no assumptions on NaN / inf
def _add_offset(out, u, weight, offset, start, stop):
    """out[i] += weight u[i + offset] for start <= i < stop (one stencil term near the matrix ends)."""
    target, source = out[start:stop], u[start + offset: stop + offset]
    for i in range(target.size):
        target[i] += weight * source[i]


@njit(cache=True, fastmath={"contract"})
def _stencil(first, last, offsets, weights, u, out, start, stop):
    """out[i] += sum_o weights[o] u[i + offsets[o]] for the rows i of both [first, last) and
    [start, stop), over the offsets that read inside u."""
    n = u.size
    span_lo, span_hi = max(start, first), min(stop, last)
    for g in range(0, offsets.size, _UNROLL):
        o0, o1, o2, o3 = offsets[g], offsets[g + 1], offsets[g + 2], offsets[g + 3]
        o4, o5, o6, o7 = offsets[g + 4], offsets[g + 5], offsets[g + 6], offsets[g + 7]
        w0, w1, w2, w3 = weights[g], weights[g + 1], weights[g + 2], weights[g + 3]
        w4, w5, w6, w7 = weights[g + 4], weights[g + 5], weights[g + 6], weights[g + 7]
        lo = max(span_lo, -o0)  # rows [lo, hi) read inside u at all eight offsets
        hi = max(lo, min(span_hi, n - o7))
        target = out[lo:hi]
        s0, s1, s2, s3 = u[lo + o0: hi + o0], u[lo + o1: hi + o1], u[lo + o2: hi + o2], u[lo + o3: hi + o3]
        s4, s5, s6, s7 = u[lo + o4: hi + o4], u[lo + o5: hi + o5], u[lo + o6: hi + o6], u[lo + o7: hi + o7]
        for i in range(target.size):
            target[i] += ((w0 * s0[i] + w1 * s1[i] + w2 * s2[i] + w3 * s3[i])
                          + (w4 * s4[i] + w5 * s5[i] + w6 * s6[i] + w7 * s7[i]))
        for q in range(g, g + _UNROLL):  # the rows where only some of the eight read inside u
            valid_lo, valid_hi = max(span_lo, -offsets[q]), min(span_hi, n - offsets[q])
            _add_offset(out, u, weights[q], offsets[q], valid_lo, min(lo, valid_hi))
            _add_offset(out, u, weights[q], offsets[q], max(hi, valid_lo), valid_hi)


@njit(cache=True)
def _first_at_least(rows, row):
    """The first r with rows[r] >= row (``rows`` ascending, uint64; ``row`` >= 0): np.searchsorted,
    which would also compile its comparisons of floats and complex numbers."""
    lo, hi, key = 0, rows.size, np.uint64(row)
    while lo < hi:
        mid = (lo + hi) // 2
        if rows[mid] < key:
            lo = mid + 1
        else:
            hi = mid
    return np.uint64(lo)


@njit(cache=True, fastmath={"contract", "reassoc"})  # reassoc: each row's sum vectorises (gathers)
def _correction(rows, indptr, indices, data, u, out, start, stop):
    """out[rows[r]] += sum_k data[k] u[indices[k]] (CSR) for the listed rows in [start, stop)."""
    for r in range(_first_at_least(rows, start), _first_at_least(rows, stop)):
        s = 0.0
        for k in range(indptr[r], indptr[r + 1]):
            s += data[k] * u[indices[k]]
        out[rows[r]] += s


@njit(cache=True)
def _rows(parts, b, u, out, start, stop):
    """out[start:stop] = (A u + b)[start:stop] for the ``Plan`` ``parts`` of A."""
    target, source = out[start:stop], b[start:stop]
    for i in range(target.size):  # a loop: numba's slice assignment is slower here
        target[i] = source[i]
    _stencil(parts.first, parts.last, parts.offsets, parts.weights, u, out, start, stop)
    _correction(parts.rows, parts.indptr, parts.indices, parts.data, u, out, start, stop)


@njit(cache=True, parallel=True)
def _apply_threaded(parts, b, u, out, blocks):
    """``apply`` over ``blocks`` equal blocks of rows shared among numba's threads."""
    n = u.size
    for block in prange(blocks):
        _rows(parts, b, u, out, n * block // blocks, n * (block + 1) // blocks)


@njit(cache=True)
def _apply_blocks(parts, b, u, out, blocks):
    """``apply`` for ``parts.blocks``: an argument, so that numba drops the branch its type (None
    or int) rules out before compiling it (parallel code is slow to compile)."""
    if blocks is None:
        _rows(parts, b, u, out, np.int64(0), u.size)  # not a literal 0, which numba compiles apart
    else:
        _apply_threaded(parts, b, u, out, blocks)


@njit(cache=True)
def apply(parts, b, u, out):
    """out = A u + b for the ``Plan`` ``parts`` of A; large matrices go through the
    threaded loop, which runs on as many threads as numba is set to."""
    _apply_blocks(parts, b, u, out, parts.blocks)
