"""The compiled loops of the explicit integrators on a fixed operator, du/dt = A u + b: numba
loops around the stencil-plus-CSR product of ``spmv`` (no temporaries per step), one per scheme with
the start function that makes its state from u0, called on chunks of steps (``explicit``) so that
Python regains control (Ctrl-C, SIGTERM, progress) several times a second; and the band check every
driver shares (``band_excess``, ``observe``) with the result they return (``Integration``).

The state is checked against the maximum principle: a stable conduction solution stays within
[lo, hi] = [min(Ti, Tb), max(Ti, Tb)] up to round-off. The largest excursion beyond that band is
returned; an explicit scheme (checked every CHECK_EVERY steps and at every output) stops at the
first check whose excursion exceeds ``tolerance`` (that of a non-finite value is inf), since for it
that is the onset of instability.
"""
from typing import NamedTuple

import numpy as np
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


@njit(cache=True, fastmath={"reassoc", "nsz", "contract"})  # no nnan / ninf: the sum must see them
def band_excess(u, lo, hi):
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
def observe(u, step, out_steps, snapshots, k_out, lo, hi, tolerance, worst):
    """After a step of an explicit loop: the band check (every CHECK_EVERY steps and at outputs) and
    the snapshot at an output step. Returns (outputs taken, worst excess, whether to stop)."""
    if step % CHECK_EVERY == 0 or step == out_steps[k_out]:
        excess = band_excess(u, lo, hi)
        worst = max(worst, excess)
        if excess > tolerance:
            return k_out, worst, True
    if step == out_steps[k_out]:
        for i in range(u.size):  # a loop: a row assignment compiles numba's shape-error message
            snapshots[k_out, i] = u[i]
        k_out += 1
    return k_out, worst, False


# Each call of a compiled explicit loop advances at most this many particle updates (steps x
# interior particles x right-hand sides per step), a small fraction of a second: Python regains
# control between calls, so Ctrl-C or SIGTERM stops a run promptly and progress is reported.
CHUNK_WORK = 50_000_000


@njit(cache=True)
def euler_start(parts, b, u0, dt):
    """Euler's state: u and the work array f."""
    return u0.copy(), np.empty_like(u0)


@njit(cache=True)
def euler(parts, b, u, f, dt, out_steps, first, last, snapshots, k_out, lo, hi, tolerance, worst):
    """Forward Euler, u^{k+1} = u^k + dt f(u^k)."""
    for step in range(first, last + 1):
        apply(parts, b, u, f)
        for i in range(u.size):
            u[i] += dt * f[i]
        k_out, worst, stopped = observe(u, step, out_steps, snapshots, k_out, lo, hi, tolerance, worst)
        if stopped:
            return k_out, worst, step
    return k_out, worst, 0


@njit(cache=True)
def leapfrog_start(parts, b, u0, dt):
    """The leapfrog's state: u, f = f(u) and the half step T^{1/2} = T^0 + dt/2 f(T^0)."""
    u = u0.copy()
    f = np.empty_like(u)
    apply(parts, b, u, f)
    return u, f, u + 0.5 * dt * f


@njit(cache=True)
def leapfrog(parts, b, u, f, half, dt, out_steps, first, last, snapshots, k_out, lo, hi, tolerance,
              worst):
    """The paper's leapfrog: T^{1/2} = T^0 + dt/2 f(T^0); T^m = T^{m-1/2} + dt/2 f(T^{m-1});
    T^{m+1/2} = T^{m-1/2} + dt f(T^m). One right-hand side per step (f(T^{m-1}) is reused)."""
    for step in range(first, last + 1):
        for i in range(u.size):
            u[i] = half[i] + 0.5 * dt * f[i]
        apply(parts, b, u, f)
        for i in range(u.size):
            half[i] += dt * f[i]
        k_out, worst, stopped = observe(u, step, out_steps, snapshots, k_out, lo, hi, tolerance, worst)
        if stopped:
            return k_out, worst, step
    return k_out, worst, 0


@njit(cache=True)
def rk4_start(parts, b, u0, dt):
    """RK4's state: u and the work arrays k1 .. k4 and stage."""
    n = u0.size
    return u0.copy(), np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)


@njit(cache=True)
def rk4(parts, b, u, k1, k2, k3, k4, stage, dt, out_steps, first, last, snapshots, k_out, lo, hi,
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
        k_out, worst, stopped = observe(u, step, out_steps, snapshots, k_out, lo, hi, tolerance, worst)
        if stopped:
            return k_out, worst, step
    return k_out, worst, 0


@njit(cache=True)
def ssp_rk3_start(parts, b, u0, dt):
    """SSP-RK3's state: u and the work arrays f and stage."""
    n = u0.size
    return u0.copy(), np.empty(n), np.empty(n)


@njit(cache=True)
def ssp_rk3(parts, b, u, f, stage, dt, out_steps, first, last, snapshots, k_out, lo, hi, tolerance,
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
        k_out, worst, stopped = observe(u, step, out_steps, snapshots, k_out, lo, hi, tolerance, worst)
        if stopped:
            return k_out, worst, step
    return k_out, worst, 0


def explicit(start, loop, rhs_per_step, op, u0, dt, out_steps, lo, hi, tolerance, progress):
    """An explicit integrator: its compiled ``loop`` called on chunks of CHUNK_WORK particle updates,
    carrying its state (from its ``start``), the snapshots taken and the worst excess from one chunk
    to the next; ``progress(step)`` after each chunk."""
    steps = np.asarray(out_steps, np.int64)
    state = start(op.parts, op.b, u0, dt)
    snapshots = np.empty((steps.size, u0.size))
    chunk = max(1, CHUNK_WORK // (u0.size * rhs_per_step))
    k_out, worst, done = 0, 0.0, 0
    while done < steps[-1]:
        last = min(done + chunk, int(steps[-1]))
        k_out, worst, failed = loop(op.parts, op.b, *state, dt, steps, done + 1, last, snapshots,
                                    k_out, float(lo), float(hi), float(tolerance), worst)
        if failed:
            return Integration(snapshots[:k_out], failed, worst)
        done = last
        progress(done)
    return Integration(snapshots, 0, worst)
