"""Runge-Kutta stepping of a right-hand side that depends on time (moving particles, grid schemes
whose flow changes): any record of ``INTEGRATORS`` with a Butcher tableau, in a Python loop over
steps and stages, with the explicit loops' band check.
"""
import numpy as np

from .integrators import INTEGRATORS
from .loops import Integration, observe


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
        k_out, worst, stopped = observe(u[:checked], step, steps, observed, k_out, lo, hi, tolerance, worst)
        if k_out > taken and observed is not snapshots:
            snapshots[taken] = u
        if stopped:
            return Integration(snapshots[:k_out], step, worst)
        progress(step)
    return Integration(snapshots, 0, worst)
