"""``dt = "accurate"``: the largest step of an implicit integrator whose time error stays below the
space error, so that the step costs no accuracy the spatial method has.

The reference is the semi-discrete solution u(t) = exp(t A) u0 + (exp(t A) - I) A^-1 b, the exact
time integral of the assembled operator, from scipy's ``expm_multiply`` (not from our integrators).
At every output time t, in percent of Ti over the interior particles:
  space error  max |u(t) - T_exact(t)|: what no time step removes;
  time error   max |u_dt(t) - u(t)|: what the step of size dt adds.
The candidates are dt = g / m, g the largest step dividing every output time and m = 1, 2, 4, 5, 8,
10, 16, 20, 25, ... (2^a 5^b, so a decimal g gives decimal steps), tried from the largest; the first
whose time error is below the space error at every output time is taken. Crank-Nicolson's error is
not monotone in dt (its fast modes ring, with amplification near -1, at large dt), so the search
runs each candidate rather than extrapolating. Below the explicit Euler limit an implicit step buys
nothing, so the search stops there.
"""
import time
from typing import NamedTuple

import numpy as np
import scipy.sparse as sp

from .integrators import integrate


class AccurateStep(NamedTuple):
    """The chosen dt (s), its time and space errors at the output times (percent of Ti), the
    number of candidates run and the seconds the search took."""

    dt: float
    time_error: np.ndarray
    space_error: np.ndarray
    tried: int
    seconds: float

    def attributes(self):
        """The search's record, as stored in the case's file."""
        return {"accurate_dt_time_error": self.time_error, "accurate_dt_space_error": self.space_error,
                "accurate_dt_tried": self.tried, "accurate_dt_search_seconds": self.seconds}


def semi_discrete(op, u0, times):
    """u at ``times`` under du/dt = A u + b, exactly in time: exp(t M) on the augmented state
    (u, 1), with M = [[A, b], [0, 0]] (degree_Celsius, shape (len(times), N))."""
    from scipy.sparse.linalg import expm_multiply  # only this search needs it

    n = op.A.shape[0]
    M = sp.bmat([[op.A, sp.csr_matrix(op.b[:, None])], [None, sp.csr_matrix((1, 1))]], format="csr")
    states, v, now = [], np.append(u0, 1.0), 0.0
    for t in times:
        v = expm_multiply((t - now) * M, v)
        states.append(v[:n])
        now = t
    return np.array(states)


def candidates(unit, smallest):
    """unit / m for m = 2^a 5^b ascending (1, 2, 4, 5, 8, 10, ...), down to ``smallest`` (s)."""
    largest_m, ms, five = unit / smallest, [], 1
    while five <= largest_m:
        m = five
        while m <= largest_m:
            ms.append(m)
            m *= 2
        five *= 5
    return [unit / m for m in sorted(ms)]


def accurate_dt(case, op, u0, exact, smallest):
    """The ``AccurateStep`` of ``case`` (an implicit integrator) on operator ``op`` from the interior
    state ``u0``; ``exact``: the analytical interior field at each output time (degree_Celsius),
    ``smallest``: the step below which the search gives up (s). None if no candidate passes."""
    start = time.perf_counter()
    times = np.array(case.times)
    reference = semi_discrete(op, u0, times)
    scale = 100.0 / abs(case.Ti)
    space = np.abs(reference - exact).max(axis=1) * scale
    for tried, dt in enumerate(candidates(case.output_step_unit, smallest), start=1):
        states = integrate(case.integrator, op, u0, dt, case.replace(dt=dt).out_steps).states
        error = np.abs(states - reference).max(axis=1) * scale
        if np.all(error < space):
            return AccurateStep(dt, error, space, tried, time.perf_counter() - start)
    return None
