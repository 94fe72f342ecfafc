"""Right-hand sides of heat in moving material: the Laplacians at the particles' current positions,
numba loops over a neighbour list's pairs (``brookshaw_rhs``, ``consistent_rhs``) or over rigid rows
(``sheared_rows_rhs``), and the ``f(t, u, out)`` an explicit integrator calls once per stage.

The split is PySPH's: the motion says where the particles are (``flows``), the neighbour search
follows them (``neighbour_lists``), and the Laplacians read positions and never know that they
moved. Two scenes use it:
- plane Couette flow (``scenes.couette.channel_particles``): the particles move along x with a
  velocity fixed per particle (a function of its row), periodic in x on [0, Lx); y never changes.
  The positions are known in closed form (``ShearMotion``); ``MovingHeat`` puts the particles
  there and asks a ``DisplacementList`` for their pairs, composing the three into the
  ``f(t, u, out)`` an explicit integrator calls once per stage (the channel's cases take
  ``ShearedRowsHeat``, the same numbers by rows: its rows move rigidly);
- the cellular flow: a box periodic in x and y, particles carried by the Taylor-Green velocity
  (``taylor_green``), their positions integrated with the temperatures (``FlowHeat``: the state is
  [T, x, y]), the list rebuilt when a particle has moved far enough (``DisplacementList``).

The kernels are ``sph.compiled_kernels`` (by ``KERNEL_FLAGS``), a moment matrix is singular by
``sph.moment_cholesky``'s one criterion (``scaled_cholesky``). The right-hand sides skip pairs at
r >= the kernel's support exactly (they contribute nothing), so a list may hold pairs farther apart
(the skin). Held particles are passed through the full temperature array: T has one entry per particle,
the held ones at their held value; ``evolving`` (index array) maps the slot k of ``out`` to particle
evolving[k], and only those slots are written.
"""
import math

import numpy as np
from numba import njit

from ..common import jit_cache  # noqa: F401  (first: sets numba's cache folder before any @njit)
from ..sph.compiled_kernels import kernel_norm, shape_of, slope_of
from ..sph.kernels import SUPPORT_FACTORS, flag_of
from ..sph.compiled_moments import scaled_cholesky
from .flows import pair_offset, taylor_green, wrap_into
from .neighbour_lists import DisplacementList


@njit(cache=True, inline="always")
def _brookshaw_weight(kernel, r2, s2, c, inv_h):
    """K = 2 alpha V W'(r) / r = c f'(R) / R (R = r / h, c = 2 alpha V norm / h^2) of a pair at
    squared distance r2; exactly 0 unless 0 < r2 < s2 (the support, squared). Branch-free: a branch
    on the support mispredicts on about half of a list with a skin, and costs more than the sqrt
    and division it would skip."""
    R = math.sqrt(max(r2, 1e-300)) * inv_h
    return c * slope_of(kernel, R) / R * ((0.0 < r2) & (r2 < s2))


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
        ddx, ddy = pair_offset(x, y, i, j, Lx, Ly)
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
        ddx, ddy = pair_offset(x, y, pi[k], pj[k], Lx, Ly)
        r2[k] = ddx * ddx + ddy * ddy
        K[k] = _brookshaw_weight(kernel, r2[k], s2, c, inv_h)
    return K, r2


@njit(cache=True, inline="always")
def _moment_solve(M, q, L, s, z, beta):
    """beta[q] = M_q^-1 (0, 0, 1, 0, 1), M_q symmetric 5 x 5 from its upper triangle M[q, :15], by
    Cholesky of its Jacobi scaling (unit diagonal, ``scaled_cholesky``). False (beta[q] = 0) if
    M_q is singular by that one criterion."""
    e = 0
    for a in range(5):
        for b in range(a, 5):
            L[b, a] = M[q, e]  # lower triangle of M_q
            e += 1
    for a in range(5):
        beta[q, a] = 0.0
    if not scaled_cholesky(L, s):
        return False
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
        ddx, ddy = pair_offset(x, y, i, j, Lx, Ly)
        r2 = ddx * ddx + ddy * ddy
        if r2 < s2 and (slot[i] < ne or slot[j] < ne):
            a = ddx * inv_h
            b = ddy * inv_h
            wk = norm * shape_of(kernel, math.sqrt(r2) * inv_h)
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
                        weight[count] = volume * norm * shape_of(kernel, R)
                        P[count, 0], P[count, 1] = a, b
                        P[count, 2], P[count, 3], P[count, 4] = 0.5 * a * a, a * b, 0.5 * b * b
                    else:
                        weight[count] = brook * slope_of(kernel, R) / R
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


def rhs_of(laplacian):
    """The right-hand side (``RHS``) of the Laplacian ``laplacian``; ValueError for a name not in
    ``RHS`` (never Brookshaw by default)."""
    if laplacian not in RHS:
        raise ValueError(f"unknown Laplacian {laplacian!r}; one of {', '.join(RHS)}")
    return RHS[laplacian]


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
        self._rhs = rhs_of(laplacian)
        self.flag = flag_of(kernel)
        self.h, self.volume, self.alpha = float(h), float(volume), float(alpha)
        self.Lx, self.Ly = float(Lx), float(Ly)
        self.reach = SUPPORT_FACTORS[self.flag] * self.h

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
    Runge-Kutta stage uses its own), takes the pairs of its ``DisplacementList`` there (rebuilt when
    some particle has moved half the skin since the last build: no bound from the flow), fills the
    full temperature array (held particles at ``held_temperature``'s entries) and calls the Laplacian.

    ``held_temperature``: one entry per particle; the held ones' entries are used, the evolving
    ones' ignored. ``laplacian``: "brookshaw" or "consistent". ``neighbours``: the
    ``DisplacementList`` to ask (default: reach = the support, ``skin``, period Lx in x, y not
    periodic, needed = the evolving). Raises ``SingularMoments`` if the consistent Laplacian meets a
    singular moment matrix.
    """

    def __init__(self, motion, evolving, held_temperature, laplacian="brookshaw",
                 kernel="cubic_spline", h=1.0, volume=1.0, alpha=1.0, skin=None, neighbours=None):
        super().__init__(laplacian, kernel, h, volume, alpha, motion.Lx, np.inf)
        self.motion = motion
        self.evolving = np.ascontiguousarray(evolving, np.int64)
        self.T = np.array(held_temperature, dtype=float)
        if neighbours is None:
            needed = np.zeros(motion.x0.size, np.bool_)
            needed[self.evolving] = True
            neighbours = DisplacementList(self.reach, skin, motion.Lx, np.inf, needed)
        self.neighbours = neighbours
        self.x = np.empty_like(motion.x0)
        self.y = np.ascontiguousarray(motion.y0, float)

    def __call__(self, t, u, out):
        self.motion.x_into(t, self.x)
        self.T[self.evolving] = u
        return self.heat(self.x, self.y, self.T, self.neighbours.pairs(self.x, self.y), self.evolving, out, t)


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
        self.consistent = rhs_of(laplacian) is consistent_rhs
        self.flag = flag_of(kernel)
        self.h, self.volume, self.alpha = float(h), float(volume), float(alpha)
        self.out = np.empty((self.last - self.first + 1, nx))
        if motion.Lx < 3.0 * SUPPORT_FACTORS[self.flag] * self.h:
            raise ValueError(f"Lx = {motion.Lx} < 3 x the support {SUPPORT_FACTORS[self.flag] * self.h}")

    def __call__(self, t, u, out):
        self.T[self.first:self.last + 1] = u.reshape(self.out.shape)
        bad = sheared_rows_rhs(self.T, self.u * t, self.dx, self.flag, self.h, self.volume, self.alpha,
                               self.first, self.last, self.consistent, self.out)
        if bad:
            raise SingularMoments(f"{bad} evolving rows have a singular moment matrix at t = {t:g} s", t)
        out[:] = self.out.ravel()
        return out
