"""Time integrators for the linear system du/dt = f(u) = A u + b on the interior particles (SPEC "Time
integration").

The explicit schemes are numba loops around the stencil-plus-CSR product of ``spmv`` (no
temporaries per step); the implicit ones factorise their matrix once per case with SuperLU. Each
returns the states at the requested step numbers, shape (len(out_steps), N_interior).
"""
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numba import njit

from .spmv import apply


@njit(cache=True)
def _euler(parts, b, u0, dt, out_steps):
    """Forward Euler, u^{k+1} = u^k + dt f(u^k)."""
    u = u0.copy()
    f = np.empty_like(u)
    snapshots = np.empty((out_steps.size, u.size))
    k_out = 0
    for step in range(1, out_steps[-1] + 1):
        apply(parts, b, u, f)
        for i in range(u.size):
            u[i] += dt * f[i]
        if step == out_steps[k_out]:
            snapshots[k_out] = u
            k_out += 1
    return snapshots


@njit(cache=True)
def _leapfrog(parts, b, u0, dt, out_steps):
    """The paper's leapfrog: T^{1/2} = T^0 + dt/2 f(T^0); T^m = T^{m-1/2} + dt/2 f(T^{m-1});
    T^{m+1/2} = T^{m-1/2} + dt f(T^m). One right-hand side per step (f(T^{m-1}) is reused)."""
    u = u0.copy()
    f = np.empty_like(u)
    apply(parts, b, u, f)
    half = u + 0.5 * dt * f
    snapshots = np.empty((out_steps.size, u.size))
    k_out = 0
    for step in range(1, out_steps[-1] + 1):
        for i in range(u.size):
            u[i] = half[i] + 0.5 * dt * f[i]
        apply(parts, b, u, f)
        for i in range(u.size):
            half[i] += dt * f[i]
        if step == out_steps[k_out]:
            snapshots[k_out] = u
            k_out += 1
    return snapshots


@njit(cache=True)
def _rk4(parts, b, u0, dt, out_steps):
    """Classical fourth-order Runge-Kutta."""
    u = u0.copy()
    n = u.size
    k1, k2, k3, k4 = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    stage = np.empty(n)
    snapshots = np.empty((out_steps.size, n))
    k_out = 0
    for step in range(1, out_steps[-1] + 1):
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
        if step == out_steps[k_out]:
            snapshots[k_out] = u
            k_out += 1
    return snapshots


def _explicit(loop):
    def integrate(op, u0, dt, out_steps):
        return loop(op.parts, op.b, u0, dt, np.asarray(out_steps, np.int64))

    integrate.__doc__ = loop.__doc__
    return integrate


def _implicit(theta):
    """theta-method: (I - theta dt A) u^{k+1} = (I + (1 - theta) dt A) u^k + dt b."""

    def integrate(op, u0, dt, out_steps):
        A, b = op.A, op.b
        eye = sp.identity(A.shape[0], format="csc")
        solve = spla.splu((eye - theta * dt * A).tocsc()).solve
        explicit_part = (eye + (1.0 - theta) * dt * A).tocsr()
        u = u0.copy()
        snapshots = np.empty((len(out_steps), u.size))
        wanted = {int(s): k for k, s in enumerate(out_steps)}
        for step in range(1, int(out_steps[-1]) + 1):
            u = solve(explicit_part @ u + dt * b)
            if step in wanted:
                snapshots[wanted[step]] = u
        return snapshots

    return integrate


INTEGRATORS = {
    "euler": _explicit(_euler),
    "leapfrog": _explicit(_leapfrog),
    "rk4": _explicit(_rk4),
    "crank_nicolson": _implicit(0.5),
    "backward_euler": _implicit(1.0),
}


def integrate(name, op, u0, dt, out_steps):
    """Advance u0 under ``op`` (an ``operator.Operator``) with integrator ``name``; the states at the
    ascending step numbers ``out_steps``."""
    return INTEGRATORS[name](op, u0, dt, out_steps)


def warm_up(name, op, u0, dt):
    """Compile or load from cache the loops of ``name`` (one step), so timing excludes compilation."""
    integrate(name, op, u0, dt, [1])
