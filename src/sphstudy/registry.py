"""The names and facts of the integrators and spatial methods, light to import (numpy only).

``Case`` validates against these records and the cost model and stability limits read them, so
``import sphstudy.case`` loads neither numba nor scipy. The implementations live elsewhere and are
found by name: an explicit integrator's numba loop is ``integrators._<name>`` (with its state
``_<name>_start``), an implicit one is the theta-method; a method's operator is
``operator.<name>_method``. Adding an integrator or a method is one ``register`` call here (plus
the loop or operator it names).
"""
import math
from dataclasses import dataclass, field

import numpy as np

from .kernels import KERNELS


@dataclass(frozen=True)
class Integrator:
    """A time integrator of du/dt = A u + b.

    ``interval``: length c of its stability interval [-c, 0] on the negative real axis in units of
    dt * lambda (inf: the whole axis, as for the implicit theta >= 1/2 schemes). ``rhs_per_step``:
    right-hand sides (or matrix products) per step, the cost model's unit.
    """

    name: str
    implicit: bool
    order: int
    rhs_per_step: int
    interval: float = math.inf
    theta: float = None  # implicit: the theta-method's weight of the new step

    def __post_init__(self):
        if self.implicit and not (self.theta is not None and 0.5 <= self.theta <= 1.0):
            raise ValueError(f"implicit integrator {self.name}: needs theta in [1/2, 1]")
        if not self.implicit and (self.theta is not None or not 0.0 < self.interval < math.inf):
            raise ValueError(f"explicit integrator {self.name}: needs a finite stability interval "
                             "and no theta")


@dataclass(frozen=True)
class Method:
    """A spatial method: the method-specific Case parameters it ``uses``, the values it fixes for
    the others (``fixes``; the rest keep their defaults), those its file names always show after
    n and its name (``head``), and the neighbours of an interior particle (a function of the
    case, for the memory estimate)."""

    name: str
    uses: tuple
    neighbours: object
    fixes: dict = field(default_factory=dict)
    head: tuple = ()


INTEGRATORS = {}
METHODS = {}


def register(record):
    """Add an ``Integrator`` or ``Method`` record under its name."""
    registry = INTEGRATORS if isinstance(record, Integrator) else METHODS
    if record.name in registry:
        raise ValueError(f"{record.name} is registered already")
    registry[record.name] = record
    return record


def implicit_integrators():
    """Names of the implicit integrators (no stability limit; the ones ``dt: accurate`` takes)."""
    return [name for name, record in INTEGRATORS.items() if record.implicit]


def _rk4_interval():
    """Where |R(z)| = 1, R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24, on the negative real axis: the real
    root of (R(z) - 1) / z = 1 + z/2 + z^2/6 + z^3/24."""
    roots = np.roots([1 / 24, 1 / 6, 1 / 2, 1])
    return -float(roots[np.abs(roots.imag) < 1e-12].real[0])


register(Integrator("euler", implicit=False, order=1, rhs_per_step=1, interval=2.0))
# The paper's leapfrog (SPEC's recurrence): with g = dt lambda the step maps (T^{m-1}, T^{m-1/2})
# by [[g/2, 1], [g^2/2, 1 + g]], whose characteristic polynomial mu^2 - (1 + 3g/2) mu + g/2 has
# both roots in the unit disc iff -1 < g <= 0 (Jury: 1 - a1 + a0 = 2 + 2g > 0): half Euler's.
register(Integrator("leapfrog", implicit=False, order=2, rhs_per_step=1, interval=1.0))
register(Integrator("rk4", implicit=False, order=4, rhs_per_step=4, interval=_rk4_interval()))
# Implicit: one sparse product and a forward and a back substitution per step.
register(Integrator("crank_nicolson", implicit=True, order=2, rhs_per_step=3, theta=0.5))
register(Integrator("backward_euler", implicit=True, order=1, rhs_per_step=3, theta=1.0))

# SPH's neighbours: the lattice sites within the kernel's support, pi s^2 / dx^2, at the largest h
# (with h_wall_ratio != 1 the smoothing length varies: smoothing.py).
register(Method("sph", uses=("h_over_dx", "h_wall_ratio", "ghost", "kernel", "laplacian", "jitter"),
                neighbours=lambda case: math.pi * (KERNELS[case.kernel].support(case.h_range[1])
                                                   / case.dx) ** 2,
                head=("h_over_dx", "ghost")))
# The five-point finite-difference reference: no kernel, so no h and no ghost particles.
register(Method("fd", uses=(), neighbours=lambda case: 4.0, fixes={"ghost": False}))
