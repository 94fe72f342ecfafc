"""The time step's arithmetic: the rules that choose dt when a case runs, and the whole-multiple
conditions that keep every output time on a step (docs/method.md, "Time integration").

A leaf beside ``parameters`` (numpy only): ``case`` validates dt against it, the solver resolves a
rule with it.
"""
import copy
import math
from fractions import Fraction

from ..common.parameters import CaseError

# The paper's output times (s); with times=None a case reports those up to t_end, and t_end.
PAPER_TIMES = (1.0, 4.0, 8.0)
# dt given as a rule, resolved when the case runs (docs/stability.md, docs/speed.md).
DT_RULES = {
    "auto": "dt_fraction of the exact stability limit",
    "accurate": "the largest step whose time error stays below the space error (implicit integrators; "
                "on a moving scene the Runge-Kutta ones, below 1 % of it by step doubling)",
}
# The largest strain per step of dt = auto where the material moves (Lagrangian SPH, the co-moving
# grid): the operator changes with the layout, so the step follows the layout at least that
# finely (docs/moving.md, "Lagrangian SPH").
MAX_STRAIN_PER_STEP = 0.05
# Output times and t_end must be whole multiples of dt within this fraction of dt.
STEP_TOLERANCE = 1e-9


def default_times(t_end):
    """Output times when none are given: the paper's 1, 4, 8 s before t_end, and t_end."""
    return tuple(t for t in PAPER_TIMES if t < t_end) + (float(t_end),)


def common_divisor(times):
    """Largest T (s) of which every time is a whole multiple (times read as decimals)."""
    common = Fraction(times[0]).limit_denominator(10**9)
    for t in times[1:]:
        f = Fraction(t).limit_denominator(10**9)
        common = Fraction(math.gcd(common.numerator * f.denominator, f.numerator * common.denominator),
                          common.denominator * f.denominator)
    return float(common)


def check_step_multiple(name, t, dt):
    """Raise CaseError unless ``t`` (s, named ``name``) is a whole multiple (>= 1) of ``dt``."""
    steps = t / dt
    if abs(steps - round(steps)) > STEP_TOLERANCE or round(steps) < 1:
        raise CaseError(
            f"<<{name}>>: {t!r} s is not a whole multiple of dt = {dt!r} s (within {STEP_TOLERANCE:g} dt)"
        )


def dt_from_limit(case, limit):
    """``case`` with dt = the largest step <= dt_fraction * limit (s) that divides every output
    time, so the outputs stay whole multiples of dt. It keeps the dt_fraction that chose dt
    (messages quote it), so it is not validated again: dt divides the outputs by construction."""
    if not math.isfinite(limit):
        raise CaseError(f"<<dt>> = 'auto': integrator {case.integrator} has no stability limit; give dt")
    unit = case.output_step_unit
    resolved = copy.copy(case)
    object.__setattr__(resolved, "dt", unit / math.ceil(unit / (case.dt_fraction * limit)))
    return resolved
