"""Time integrators: one ``Integrator`` record per scheme, in ``INTEGRATORS``, with what the
solver, the cost model and the stability limits need of it (SPEC "Time integration").

A record holds the scheme's order, its right-hand sides per step (the cost model's unit), either
the theta of an implicit theta-method or, for an explicit scheme, its amplification (the step's
matrix for du/dt = lambda u; the real stability interval is derived from it, the complex-plane
limits of ``nonsymmetric`` read it), its Butcher tableau if it is a Runge-Kutta scheme, and its
compiled loop and start function.

For the linear system du/dt = A u + b of a fixed operator, the explicit schemes are numba loops
around the stencil-plus-CSR product of ``spmv`` (no temporaries per step), called on chunks of
steps so that Python regains control (Ctrl-C, SIGTERM, progress) several times a second; the
implicit ones factorise their matrix once per case with SuperLU. For a right-hand side that
depends on time (moving particles), ``runge_kutta`` drives any record with a tableau.

The state is checked against the maximum principle: a stable conduction solution stays within
[lo, hi] = [min(Ti, Tb), max(Ti, Tb)] up to round-off. The largest excursion beyond that band is
returned; an explicit scheme (checked every CHECK_EVERY steps and at every output) stops at the
first check whose excursion exceeds ``tolerance`` (that of a non-finite value is inf), since for it
that is the onset of instability. The implicit schemes are unconditionally
stable and stop only on non-finite values: Crank-Nicolson's bounded ringing leaves the band legally.
"""
import math
from dataclasses import dataclass, field
from fractions import Fraction
from typing import NamedTuple

import numpy as np
import scipy.sparse as sp
from numba import njit

from ..common import jit_cache  # noqa: F401  (first: sets numba's cache folder before any @njit)
from ..sph.spmv import apply


# The explicit loops check the band every CHECK_EVERY steps and at every output step: a blow-up
# grows by a factor > 1 per step, so it is caught within a few steps of its onset, while the scan
# costs an eighth of what it would every step.
CHECK_EVERY = 8


class Integration(NamedTuple):
    """Result of a run: states at the output steps reached, the step at which the run was stopped
    (0 if it completed), and the largest excursion beyond [lo, hi] seen (degree_Celsius)."""

    states: np.ndarray  # (number of output steps reached, N_interior)
    failed_step: int
    overshoot: float


def _polynomial(coefficients):
    """A polynomial's coefficients, ascending, as exact fractions with trailing zeros dropped."""
    exact = [Fraction(c) for c in coefficients]
    while len(exact) > 1 and exact[-1] == 0:
        exact.pop()
    return tuple(exact)


def _times(p, q):
    """The product of two polynomials (exact coefficients, ascending)."""
    product = [Fraction(0)] * (len(p) + len(q) - 1)
    for i, a in enumerate(p):
        for j, c in enumerate(q):
            product[i + j] += a * c
    return _polynomial(product)


def _plus(p, q, scale=1):
    """p + scale q (exact coefficients, ascending)."""
    n = max(len(p), len(q))
    return _polynomial([(p[i] if i < len(p) else 0) + scale * (q[i] if i < len(q) else 0)
                        for i in range(n)])


def _negative_real_roots(p):
    """The real roots z < 0 of the polynomial p (ascending coefficients; a root at 0 is divided out
    first), from numpy's companion-matrix eigenvalues."""
    p = list(p)
    while len(p) > 1 and p[0] == 0:
        p.pop(0)
    if len(p) < 2:
        return []
    roots = np.roots([float(c) for c in reversed(p)])
    real = roots[np.abs(roots.imag) <= 1e-12 * np.maximum(1.0, np.abs(roots))].real
    return [float(z) for z in real if z < 0.0]


@dataclass(frozen=True)
class Tableau:
    """Butcher tableau of an explicit Runge-Kutta scheme: ``a``, one row per stage, row i holding
    a_i0 .. a_i,i-1 (the strictly lower triangle, so the first row is empty), and the weights ``b``;
    the nodes c_i are the row sums. Entries are exact fractions (ints or strings such as "1/6")."""

    a: tuple
    b: tuple

    def __post_init__(self):
        a = tuple(tuple(Fraction(x) for x in row) for row in self.a)
        b = tuple(Fraction(x) for x in self.b)
        if len(a) != len(b) or any(len(row) != i for i, row in enumerate(a)):
            raise ValueError("a tableau needs one row of a per weight, row i with i entries")
        if sum(b) != 1:
            raise ValueError(f"the weights of a consistent tableau sum to 1, not {sum(b)}")
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)

    @property
    def c(self):
        """The nodes: stage i is evaluated at t + c_i dt."""
        return tuple(sum(row, Fraction(0)) for row in self.a)

    @property
    def stages(self):
        return len(self.b)

    def stability_polynomial(self):
        """R(z) with u^{k+1} = R(dt lambda) u^k on du/dt = lambda u, coefficients ascending (exact):
        R(z) = 1 + sum_k z^k b^T a^(k-1) 1, a polynomial of degree <= stages for an explicit
        tableau."""
        coefficients, v = [Fraction(1)], [Fraction(1)] * self.stages
        for _ in range(self.stages):
            coefficients.append(sum(bi * vi for bi, vi in zip(self.b, v)))
            v = [sum((aij * v[j] for j, aij in enumerate(row)), Fraction(0)) for row in self.a]
        return _polynomial(coefficients)


@dataclass(frozen=True)
class Amplification:
    """An explicit scheme applied to du/dt = lambda u: its state is multiplied each step by a matrix
    M(z), z = dt lambda, whose entries are polynomials in z (``matrix``: rows of entries, each entry
    its coefficients, ascending, exact). 1 x 1 for a one-step scheme (M = [[R(z)]]); 2 x 2 for the
    leapfrog's (T^{m-1}, T^{m-1/2}). The scheme is stable at z iff the spectral radius of M(z) is
    at most 1 (``radius``); ``interval()`` is where that first fails on the negative real axis."""

    matrix: tuple

    def __post_init__(self):
        matrix = tuple(tuple(_polynomial(entry) for entry in row) for row in self.matrix)
        if len(matrix) not in (1, 2) or any(len(row) != len(matrix) for row in matrix):
            raise ValueError("an amplification matrix is 1 x 1 or 2 x 2")
        object.__setattr__(self, "matrix", matrix)

    @classmethod
    def of(cls, polynomial):
        """The amplification [[R(z)]] of a one-step scheme with stability polynomial R (ascending)."""
        return cls(((tuple(polynomial),),))

    def characteristic(self):
        """(trace, determinant) of M(z) as polynomials in z (exact, ascending); for 1 x 1, (R, R)."""
        m = self.matrix
        if len(m) == 1:
            return m[0][0], m[0][0]
        return _plus(m[0][0], m[1][1]), _plus(_times(m[0][0], m[1][1]), _times(m[0][1], m[1][0]), -1)

    def radius(self, z):
        """Spectral radius of M(z), elementwise over the complex array z."""
        z = np.asarray(z, complex)
        evaluate = lambda p: np.polynomial.polynomial.polyval(z, [float(c) for c in p])  # noqa: E731
        if len(self.matrix) == 1:
            return np.abs(evaluate(self.matrix[0][0]))
        trace, det = (evaluate(p) for p in self.characteristic())
        d = np.sqrt(trace * trace - 4.0 * det + 0j)
        return 0.5 * np.maximum(np.abs(trace + d), np.abs(trace - d))

    def interval(self):
        """Length c of the stability interval [-c, 0] in units of dt lambda: the negative real z
        nearest 0 where an eigenvalue mu of M(z) reaches the unit circle, mu = 1 (det(I - M) = 0),
        mu = -1 (det(I + M) = 0) or, for 2 x 2, a complex pair (det M = 1 with trace^2 < 4 det M);
        exact roots of polynomials, so c is known to round-off. inf if there is none."""
        trace, det = self.characteristic()
        if len(self.matrix) == 1:
            candidates = _negative_real_roots(_plus((1,), trace, -1))  # R = 1
            candidates += _negative_real_roots(_plus((1,), trace))  # R = -1
        else:
            candidates = _negative_real_roots(_plus(_plus((1,), trace, -1), det))
            candidates += _negative_real_roots(_plus(_plus((1,), trace), det))
            candidates += [z for z in _negative_real_roots(_plus(det, (1,), -1))
                           if _complex_pair(trace, det, z)]
        return -max(candidates) if candidates else math.inf


def _complex_pair(trace, det, z):
    """Whether M(z)'s eigenvalues are a complex pair at real z: trace^2 < 4 det."""
    value = lambda p: float(np.polynomial.polynomial.polyval(z, [float(c) for c in p]))  # noqa: E731
    return value(trace) ** 2 < 4.0 * value(det)


@dataclass(frozen=True)
class Integrator:
    """A time integrator: its ``name``, ``order`` and right-hand sides (or matrix products) per step
    (``rhs_per_step``, the cost model's unit).

    Implicit: ``theta``, the theta-method's weight of the new step (1/2 <= theta <= 1: stable on the
    whole negative real axis). Explicit: its ``amplification``, given directly or, for a
    Runge-Kutta scheme, derived from its Butcher ``tableau`` (which ``runge_kutta`` also steps
    with), and its compiled ``loop`` over a chunk of steps with the ``start`` function that makes
    the loop's state from u0. ``interval``: length c of the stability interval [-c, 0] on the
    negative real axis in units of dt lambda, derived from the amplification (inf if implicit).
    """

    name: str
    order: int
    rhs_per_step: int
    theta: float = None
    tableau: Tableau = None
    amplification: Amplification = None
    loop: object = None
    start: object = None
    interval: float = field(init=False)

    def __post_init__(self):
        explicit_parts = (self.tableau, self.amplification, self.loop, self.start)
        if self.implicit:
            if not 0.5 <= self.theta <= 1.0 or any(part is not None for part in explicit_parts):
                raise ValueError(f"implicit integrator {self.name}: needs theta in [1/2, 1] and no "
                                 "tableau, amplification or loop")
            object.__setattr__(self, "interval", math.inf)
            return
        if self.tableau is not None:
            if self.amplification is not None:
                raise ValueError(f"{self.name}: its tableau gives its amplification; do not give both")
            if self.tableau.stages != self.rhs_per_step:
                raise ValueError(f"{self.name}: {self.tableau.stages} stages, one right-hand side each")
            object.__setattr__(self, "amplification",
                               Amplification.of(self.tableau.stability_polynomial()))
        if self.amplification is None or self.loop is None or self.start is None:
            raise ValueError(f"explicit integrator {self.name}: needs a tableau or an amplification, "
                             "and its loop and start")
        interval = self.amplification.interval()
        inside = np.linspace(-interval, 0.0, 257)[1:-1] if math.isfinite(interval) else []
        if not math.isfinite(interval) or np.any(self.amplification.radius(inside) > 1.0 + 1e-12):
            raise ValueError(f"explicit integrator {self.name}: needs a finite stability interval "
                             "[-c, 0] with c > 0")
        object.__setattr__(self, "interval", interval)

    @property
    def implicit(self):
        return self.theta is not None


@njit(cache=True, fastmath={"reassoc", "nsz", "contract"})  # no nnan / ninf: the sum must see them
def _excess(u, lo, hi):
    """Largest distance of u outside [lo, hi]; inf if any value is not finite (which makes the sum
    non-finite)."""
    smallest, largest, total = np.inf, -np.inf, 0.0
    for i in range(u.size):
        v = u[i]
        smallest = v if v < smallest else smallest
        largest = v if v > largest else largest
        total += v
    if not np.isfinite(total):
        return np.inf
    return max(0.0, largest - hi, lo - smallest)


@njit(cache=True)
def _observe(u, step, out_steps, snapshots, k_out, lo, hi, tolerance, worst):
    """After a step of an explicit loop: the band check (every CHECK_EVERY steps and at outputs) and
    the snapshot at an output step. Returns (outputs taken, worst excess, whether to stop)."""
    if step % CHECK_EVERY == 0 or step == out_steps[k_out]:
        excess = _excess(u, lo, hi)
        worst = max(worst, excess)
        if excess > tolerance:
            return k_out, worst, True
    if step == out_steps[k_out]:
        snapshots[k_out] = u
        k_out += 1
    return k_out, worst, False


# Each call of a compiled explicit loop advances at most this many particle updates (steps x
# interior particles x right-hand sides per step), a small fraction of a second: Python regains
# control between calls, so Ctrl-C or SIGTERM stops a run promptly and progress is reported.
CHUNK_WORK = 50_000_000


@njit(cache=True)
def _euler_start(parts, b, u0, dt):
    """Euler's state: u and the work array f."""
    return u0.copy(), np.empty_like(u0)


@njit(cache=True)
def _euler(parts, b, u, f, dt, out_steps, first, last, snapshots, k_out, lo, hi, tolerance, worst):
    """Forward Euler, u^{k+1} = u^k + dt f(u^k)."""
    for step in range(first, last + 1):
        apply(parts, b, u, f)
        for i in range(u.size):
            u[i] += dt * f[i]
        k_out, worst, stopped = _observe(u, step, out_steps, snapshots, k_out, lo, hi, tolerance, worst)
        if stopped:
            return k_out, worst, step
    return k_out, worst, 0


@njit(cache=True)
def _leapfrog_start(parts, b, u0, dt):
    """The leapfrog's state: u, f = f(u) and the half step T^{1/2} = T^0 + dt/2 f(T^0)."""
    u = u0.copy()
    f = np.empty_like(u)
    apply(parts, b, u, f)
    return u, f, u + 0.5 * dt * f


@njit(cache=True)
def _leapfrog(parts, b, u, f, half, dt, out_steps, first, last, snapshots, k_out, lo, hi, tolerance,
              worst):
    """The paper's leapfrog: T^{1/2} = T^0 + dt/2 f(T^0); T^m = T^{m-1/2} + dt/2 f(T^{m-1});
    T^{m+1/2} = T^{m-1/2} + dt f(T^m). One right-hand side per step (f(T^{m-1}) is reused)."""
    for step in range(first, last + 1):
        for i in range(u.size):
            u[i] = half[i] + 0.5 * dt * f[i]
        apply(parts, b, u, f)
        for i in range(u.size):
            half[i] += dt * f[i]
        k_out, worst, stopped = _observe(u, step, out_steps, snapshots, k_out, lo, hi, tolerance, worst)
        if stopped:
            return k_out, worst, step
    return k_out, worst, 0


@njit(cache=True)
def _rk4_start(parts, b, u0, dt):
    """RK4's state: u and the work arrays k1 .. k4 and stage."""
    n = u0.size
    return u0.copy(), np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)


@njit(cache=True)
def _rk4(parts, b, u, k1, k2, k3, k4, stage, dt, out_steps, first, last, snapshots, k_out, lo, hi,
         tolerance, worst):
    """Classical fourth-order Runge-Kutta."""
    n = u.size
    for step in range(first, last + 1):
        apply(parts, b, u, k1)
        for i in range(n):
            stage[i] = u[i] + 0.5 * dt * k1[i]
        apply(parts, b, stage, k2)
        for i in range(n):
            stage[i] = u[i] + 0.5 * dt * k2[i]
        apply(parts, b, stage, k3)
        for i in range(n):
            stage[i] = u[i] + dt * k3[i]
        apply(parts, b, stage, k4)
        for i in range(n):
            u[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        k_out, worst, stopped = _observe(u, step, out_steps, snapshots, k_out, lo, hi, tolerance, worst)
        if stopped:
            return k_out, worst, step
    return k_out, worst, 0


@njit(cache=True)
def _ssp_rk3_start(parts, b, u0, dt):
    """SSP-RK3's state: u and the work arrays f and stage."""
    n = u0.size
    return u0.copy(), np.empty(n), np.empty(n)


@njit(cache=True)
def _ssp_rk3(parts, b, u, f, stage, dt, out_steps, first, last, snapshots, k_out, lo, hi, tolerance,
             worst):
    """Shu and Osher's three-stage strong-stability-preserving Runge-Kutta, in its convex form:
    u1 = u + dt f(u); u2 = 3/4 u + 1/4 (u1 + dt f(u1)); u^{k+1} = 1/3 u + 2/3 (u2 + dt f(u2))."""
    n = u.size
    for step in range(first, last + 1):
        apply(parts, b, u, f)
        for i in range(n):
            stage[i] = u[i] + dt * f[i]
        apply(parts, b, stage, f)
        for i in range(n):
            stage[i] = 0.75 * u[i] + 0.25 * (stage[i] + dt * f[i])
        apply(parts, b, stage, f)
        for i in range(n):
            u[i] = u[i] / 3.0 + 2.0 / 3.0 * (stage[i] + dt * f[i])
        k_out, worst, stopped = _observe(u, step, out_steps, snapshots, k_out, lo, hi, tolerance, worst)
        if stopped:
            return k_out, worst, step
    return k_out, worst, 0


def _explicit(record, op, u0, dt, out_steps, lo, hi, tolerance, progress):
    """An explicit integrator: the record's compiled loop called on chunks of CHUNK_WORK particle
    updates, carrying its state (from the record's ``start``), the snapshots taken and the worst
    excess from one chunk to the next; ``progress(step)`` after each chunk."""
    steps = np.asarray(out_steps, np.int64)
    state = record.start(op.parts, op.b, u0, dt)
    snapshots = np.empty((steps.size, u0.size))
    chunk = max(1, CHUNK_WORK // (u0.size * record.rhs_per_step))
    k_out, worst, done = 0, 0.0, 0
    while done < steps[-1]:
        last = min(done + chunk, int(steps[-1]))
        k_out, worst, failed = record.loop(op.parts, op.b, *state, dt, steps, done + 1, last,
                                           snapshots, k_out, float(lo), float(hi), float(tolerance),
                                           worst)
        if failed:
            return Integration(snapshots[:k_out], failed, worst)
        done = last
        progress(done)
    return Integration(snapshots, 0, worst)


def _implicit(record, op, u0, dt, out_steps, lo, hi, tolerance, progress):
    """theta-method: (I - theta dt A) u^{k+1} = (I + (1 - theta) dt A) u^k + dt b."""
    import scipy.sparse.linalg as spla  # here, not above: explicit runs do without it

    theta = record.theta
    A, b = op.A, op.b
    eye = sp.identity(A.shape[0], format="csc")
    # For symmetric A, I - theta dt A is symmetric positive definite: a symmetric ordering
    # without pivoting halves SuperLU's fill (and its solve time) against the default column
    # ordering. A non-symmetric A (the consistent Laplacian) takes the general, pivoting options.
    symmetric = dict(permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                     options={"SymmetricMode": True})
    solve = spla.splu((eye - theta * dt * A).tocsc(),
                      **(symmetric if op.symmetric else {})).solve
    explicit_part = (eye + (1.0 - theta) * dt * A).tocsr()
    u = u0.copy()
    snapshots = np.empty((len(out_steps), u.size))
    wanted = {int(s): k for k, s in enumerate(out_steps)}
    worst = 0.0
    for step in range(1, int(out_steps[-1]) + 1):
        u = solve(explicit_part @ u + dt * b)
        excess = _excess(u, lo, hi)
        if excess == np.inf:
            return Integration(snapshots[: np.searchsorted(out_steps, step)], step, excess)
        worst = max(worst, excess)
        if step in wanted:
            snapshots[wanted[step]] = u
        progress(step)
    return Integration(snapshots, 0, worst)


# The integrators. Euler, RK4 and SSP-RK3 are Runge-Kutta schemes: their amplification is their
# tableau's stability polynomial (1 + z, and sum z^k / k! up to k = 4 and 3).
INTEGRATORS = {record.name: record for record in (
    Integrator("euler", order=1, rhs_per_step=1, tableau=Tableau(a=((),), b=(1,)),
               loop=_euler, start=_euler_start),
    # The paper's leapfrog (SPEC's recurrence): with z = dt lambda the step maps (T^{m-1}, T^{m-1/2})
    # by [[z/2, 1], [z^2/2, 1 + z]], whose characteristic polynomial mu^2 - (1 + 3z/2) mu + z/2 has
    # both roots in the unit disc iff -1 < z <= 0 (Jury: 1 - a1 + a0 = 2 + 2z > 0): half Euler's.
    Integrator("leapfrog", order=2, rhs_per_step=1,
               amplification=Amplification((((0, "1/2"), (1,)), ((0, 0, "1/2"), (1, 1)))),
               loop=_leapfrog, start=_leapfrog_start),
    Integrator("rk4", order=4, rhs_per_step=4,
               tableau=Tableau(a=((), ("1/2",), (0, "1/2"), (0, 0, 1)),
                               b=("1/6", "1/3", "1/3", "1/6")),
               loop=_rk4, start=_rk4_start),
    # Shu and Osher's SSP-RK3 (convex combinations of Euler steps; the loop steps in that form).
    Integrator("ssp_rk3", order=3, rhs_per_step=3,
               tableau=Tableau(a=((), (1,), ("1/4", "1/4")), b=("1/6", "1/6", "2/3")),
               loop=_ssp_rk3, start=_ssp_rk3_start),
    # Implicit: one sparse product and a forward and a back substitution per step.
    Integrator("crank_nicolson", order=2, rhs_per_step=3, theta=0.5),
    Integrator("backward_euler", order=1, rhs_per_step=3, theta=1.0),
)}


def implicit_integrators():
    """Names of the implicit integrators (no stability limit; the ones ``dt: accurate`` takes)."""
    return [name for name, record in INTEGRATORS.items() if record.implicit]


def integrate(name, op, u0, dt, out_steps, bounds=(-np.inf, np.inf), tolerance=np.inf,
              progress=lambda step: None):
    """Advance u0 under ``op`` (an ``operator.Operator``) with integrator ``name`` to the ascending
    step numbers ``out_steps``, checking every step against the band ``bounds`` (see module doc);
    ``progress(step)`` is called with the steps done at least every CHUNK_WORK particle updates."""
    record = INTEGRATORS[name]
    run = _implicit if record.implicit else _explicit
    return run(record, op, u0, dt, out_steps, *bounds, tolerance, progress)


def runge_kutta(integrator, f, u0, t0, dt, out_steps, bounds=(-np.inf, np.inf), tolerance=np.inf,
                progress=lambda step: None, checked=None, after_step=None):
    """Advance du/dt = f(t, u) from u0 at time t0 (s) by steps of dt with the Butcher tableau of
    ``integrator`` (a name or record of ``INTEGRATORS``) to the ascending step numbers
    ``out_steps``: a right-hand side that depends on time, such as moving particles'.

    ``f(t, u, out)`` writes du/dt at time t into ``out`` and must not change u; stage i is evaluated
    at t + c_i dt. A Python loop over steps and stages (a right-hand side costing tens of
    microseconds or more dwarfs it). The band check is the explicit loops' (every CHECK_EVERY steps
    and at every output, stopping at the first excess over ``tolerance``), the result an
    ``Integration``; ``progress(step)`` after every step. For a fixed operator f = A u + b, the
    same scheme's compiled loop (``integrate``) gives the same result to round-off, faster.

    ``checked``: how many leading entries of u the band check reads (the temperatures, where the
    positions follow them; default all). ``after_step(step, t, u)``: called after each step with
    u at time t, before the check; it may change u in place (a remeshing or a shift: PySPH's
    post-step tools)."""
    record = INTEGRATORS[integrator] if isinstance(integrator, str) else integrator
    if record.tableau is None:
        kind = "implicit" if record.implicit else "not a Runge-Kutta scheme"
        driven = ", ".join(name for name, r in INTEGRATORS.items() if r.tableau is not None)
        raise ValueError(f"runge_kutta: {record.name} has no Butcher tableau ({kind}); it drives "
                         f"{driven}")
    a = [[float(x) for x in row] for row in record.tableau.a]
    b = [float(x) for x in record.tableau.b]
    c = [float(x) for x in record.tableau.c]
    steps = np.asarray(out_steps, np.int64)
    lo, hi, tolerance = float(bounds[0]), float(bounds[1]), float(tolerance)
    u = np.array(u0, dtype=float)
    k = np.empty((len(b), u.size))
    stage = np.empty_like(u)
    snapshots = np.empty((steps.size, u.size))
    checked = u.size if checked is None else int(checked)
    # The band check snapshots what it checks; the positions that follow are copied beside them.
    observed = snapshots if checked == u.size else np.empty((steps.size, checked))
    k_out, worst = 0, 0.0
    for step in range(1, int(steps[-1]) + 1):
        t = t0 + (step - 1) * dt
        for i, row in enumerate(a):
            if any(row):
                stage[:] = u
                for j, weight in enumerate(row):
                    if weight:
                        stage += (weight * dt) * k[j]
                f(t + c[i] * dt, stage, k[i])
            else:
                f(t + c[i] * dt, u, k[i])
        for i, weight in enumerate(b):
            if weight:
                u += (weight * dt) * k[i]
        if after_step is not None:
            after_step(step, t0 + step * dt, u)
        taken = k_out
        k_out, worst, stopped = _observe(u[:checked], step, steps, observed, k_out, lo, hi, tolerance, worst)
        if k_out > taken and observed is not snapshots:
            snapshots[taken] = u
        if stopped:
            return Integration(snapshots[:k_out], step, worst)
        progress(step)
    return Integration(snapshots, 0, worst)


def warm_up(name, op, u0, dt):
    """Compile or load from cache the loops of ``name`` (one step), so timing excludes compilation."""
    integrate(name, op, u0, dt, [1], (0.0, 1.0), 1.0)
