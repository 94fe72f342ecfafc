"""Time integrators: one ``Integrator`` record per scheme, in ``INTEGRATORS``, with what the
solver, the cost model and the stability limits need of it (SPEC "Time integration").

A record holds the scheme's order, its right-hand sides per step (the cost model's unit), either
the theta of an implicit theta-method or, for an explicit scheme, its amplification (the step's
matrix for du/dt = lambda u, ``amplification``; the real stability interval is derived from it, the
complex-plane limits of ``nonsymmetric`` read it), its Butcher tableau if it is a Runge-Kutta
scheme, and which of the compiled loops of ``loops`` steps it.

The records are plain data: planning a study reads them without numba or scipy. ``integrate``
runs a record on a fixed operator, importing its implementation then (``loops``, or ``implicit``'s
SuperLU); for a right-hand side that depends on time (moving particles), ``runge_kutta`` drives any
record with a tableau.
"""
import math
from dataclasses import dataclass, field

import numpy as np

from .amplification import Amplification, Tableau


@dataclass(frozen=True)
class Integrator:
    """A time integrator: its ``name``, ``order`` and right-hand sides (or matrix products) per step
    (``rhs_per_step``, the cost model's unit).

    Implicit: ``theta``, the theta-method's weight of the new step (1/2 <= theta <= 1: stable on the
    whole negative real axis). Explicit: its ``amplification``, given directly or, for a
    Runge-Kutta scheme, derived from its Butcher ``tableau`` (which ``runge_kutta`` also steps
    with), and ``compiled``: a function of the ``loops`` module giving the scheme's (start, loop)
    there, the loop over a chunk of steps and the function that makes its state from u0 (read when
    a case runs: ``run``). ``interval``: length c of the stability interval [-c, 0] on the
    negative real axis in units of dt lambda, derived from the amplification (inf if implicit).
    """

    name: str
    order: int
    rhs_per_step: int
    theta: float = None
    tableau: Tableau = None
    amplification: Amplification = None
    compiled: object = None
    interval: float = field(init=False)

    def __post_init__(self):
        explicit_parts = (self.tableau, self.amplification, self.compiled)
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
        if self.amplification is None or self.compiled is None:
            raise ValueError(f"explicit integrator {self.name}: needs a tableau or an amplification, "
                             "and its compiled loop")
        interval = self.amplification.interval()
        inside = np.linspace(-interval, 0.0, 257)[1:-1] if math.isfinite(interval) else []
        if not math.isfinite(interval) or np.any(self.amplification.radius(inside) > 1.0 + 1e-12):
            raise ValueError(f"explicit integrator {self.name}: needs a finite stability interval "
                             "[-c, 0] with c > 0")
        object.__setattr__(self, "interval", interval)

    @property
    def implicit(self):
        return self.theta is not None

    def run(self, op, u0, dt, out_steps, lo, hi, tolerance, progress):
        """The scheme on the fixed operator ``op`` (see ``integrate``): SuperLU's theta-method if
        implicit, else its compiled loop in chunks (both imported here, when a case runs)."""
        if self.implicit:
            from . import implicit
            return implicit.theta_method(self.theta, op, u0, dt, out_steps, lo, hi, tolerance,
                                         progress)
        from . import loops
        start, loop = self.compiled(loops)
        return loops.explicit(start, loop, self.rhs_per_step, op, u0, dt, out_steps, lo, hi,
                              tolerance, progress)


# The integrators. Euler, RK4 and SSP-RK3 are Runge-Kutta schemes: their amplification is their
# tableau's stability polynomial (1 + z, and sum z^k / k! up to k = 4 and 3).
INTEGRATORS = {record.name: record for record in (
    Integrator("euler", order=1, rhs_per_step=1, tableau=Tableau(a=((),), b=(1,)),
               compiled=lambda loops: (loops.euler_start, loops.euler)),
    # The paper's leapfrog (SPEC's recurrence): with z = dt lambda the step maps (T^{m-1}, T^{m-1/2})
    # by [[z/2, 1], [z^2/2, 1 + z]], whose characteristic polynomial mu^2 - (1 + 3z/2) mu + z/2 has
    # both roots in the unit disc iff -1 < z <= 0 (Jury: 1 - a1 + a0 = 2 + 2z > 0): half Euler's.
    Integrator("leapfrog", order=2, rhs_per_step=1,
               amplification=Amplification((((0, "1/2"), (1,)), ((0, 0, "1/2"), (1, 1)))),
               compiled=lambda loops: (loops.leapfrog_start, loops.leapfrog)),
    Integrator("rk4", order=4, rhs_per_step=4,
               tableau=Tableau(a=((), ("1/2",), (0, "1/2"), (0, 0, 1)),
                               b=("1/6", "1/3", "1/3", "1/6")),
               compiled=lambda loops: (loops.rk4_start, loops.rk4)),
    # Shu and Osher's SSP-RK3 (convex combinations of Euler steps; the loop steps in that form).
    Integrator("ssp_rk3", order=3, rhs_per_step=3,
               tableau=Tableau(a=((), (1,), ("1/4", "1/4")), b=("1/6", "1/6", "2/3")),
               compiled=lambda loops: (loops.ssp_rk3_start, loops.ssp_rk3)),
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
    step numbers ``out_steps``, checking the band ``bounds`` (``loops``: an explicit scheme stops
    at the first check beyond ``tolerance``, an implicit one on a non-finite value);
    ``progress(step)`` is called with the steps done at least every ``loops.CHUNK_WORK`` particle
    updates."""
    return INTEGRATORS[name].run(op, u0, dt, out_steps, *bounds, tolerance, progress)


def warm_up(name, op, u0, dt):
    """Compile or load from cache the loops of ``name`` (one step), so timing excludes compilation."""
    integrate(name, op, u0, dt, [1], (0.0, 1.0), 1.0)
