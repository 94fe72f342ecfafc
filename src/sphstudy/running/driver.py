"""One case driver: a case from its problem to its file content, for fixed and moving scenes alike.

A problem (``fixed_problem.FixedProblem``, or a moving one chosen by ``solver.problem_kind``) is
built from (case, scene) and gives what differs between methods:
- ``load()`` (static): compiled code loaded before the build is timed;
- ``attrs`` (its counts and what its method adds), ``limits`` (the stability limits: ``dt_limit``
  the one of the case's integrator, 0 for a mode that grows), ``accuracy`` (bounds of dt beyond
  stability, s), ``monotone`` (whether the scheme keeps the maximum principle exactly),
  ``breakdowns`` (the exceptions of a method that breaks down on its particles, with their ``t``);
- ``accurate(case)`` (dt = accurate: the case to step, and attributes of the choice; or raise
  ``Refusal``) and ``dt_without_limit(case)`` (dt = auto where no limit binds);
- ``warm_up(stepped)``, ``step(stepped, band, tolerance, progress)`` (the run: the case as
  stepped, its ``integrators.Integration``, attributes), ``record(case, states, attrs)`` (the
  ``CaseData``) and ``diagnostics(case, states)`` (extra series, not checked for finiteness).

The driver writes the rest once: the memory refusal, the attributes every case carries, the dt
rule, the refusal above the limit, the band tolerance, the warm-up (compilation is not timed), the
progress line, the failure records (refused, unstable, a breakdown), the non-finite check and the
timings. docs/moving.md ("One driver") says how the two former drivers' differences were resolved.
"""
import copy
import math
import time

import numpy as np

from ..cases import cost
from ..common.parameters import CaseError
from ..scenes import SCENES
from ..stepping.timestep import dt_from_limit
from .outcome import RunFailure, case_attributes, failure_record, provenance

# A step leaving [min(Ti, Tb), max(Ti, Tb)] by more than this fraction of |Ti - Tb| violates the
# maximum principle beyond round-off (stable runs leave the band by a few machine epsilons).
BAND_TOLERANCE = 1e-9
# A scheme that is not monotone (the consistent Laplacian, WENO5, the spectral method, a remeshing)
# keeps the maximum principle only approximately: near its limit a stable run overshoots (up to
# 1.25 |Ti - Tb| at 0.99 of its limit on the plate; docs/consistent.md). Within its limit such a
# run is stopped only beyond this fraction of |Ti - Tb| (or when not finite); above it
# (allow_unstable) the tight BAND_TOLERANCE holds.
LOOSE_BAND_TOLERANCE = 10.0
# dt within this fraction above the limit counts as at the limit: a dt computed from the limit
# carries round-off (limit -> dt -> limit), which is no reason to refuse it.
REFUSAL_SLACK = 1e-12


class Refusal(Exception):
    """A problem finds no dt to run (its reason, the failure record's)."""


def drive(case, kind, progress):
    """The content (``files.netcdf.CaseData``) of ``case`` solved as a problem of class ``kind``;
    ``progress`` (a ``progress.Progress``) follows the stepping. ``case_seconds``: the whole call.

    Raises RunFailure with a failure record: status "refused" (memory, dt above the limit, a mode
    that does not decay, no accurate dt) or "unstable" (the band left, a non-finite result, a
    method's breakdown)."""
    case_start = time.perf_counter()
    title = f"sphstudy case {case.name()}"
    too_large = cost.memory_refusal(case)
    if too_large is not None:
        reason = f"refused: {CaseError(too_large)}"
        raise RunFailure(reason, failure_record({"title": title, **case_attributes(case), **provenance()},
                                                "refused", reason))
    scene = SCENES[case.scene]
    kind.load()
    start = time.perf_counter()
    problem = kind(case, scene)
    build_seconds = time.perf_counter() - start
    limits = problem.limits
    attrs = {
        "title": title,
        "Conventions": "CF-1.11",
        **case_attributes(case),
        "dx": case.dx,
        "h": case.h,
        **problem.attrs,
        # The maximum principle's band (degree_Celsius): the run must stay inside it.
        **dict(zip(("band_low", "band_high"), scene.band(case))),
        **limits,
        **problem.accuracy,
        "build_seconds": build_seconds,
        **provenance(),
        "dt_used": np.nan,
        "n_steps": 0,
    }
    band = attrs["band_low"], attrs["band_high"]
    limit = limits["dt_limit"]

    def refuse(reason):
        return RunFailure(reason, failure_record(attrs, "refused", reason))

    # A limit of 0: some eigenvalue does not have a negative real part (nonsymmetric.py).
    if not limit > 0:
        raise refuse(_growing(case, limits))
    try:
        stepped, chosen = _apply_dt_rule(case, problem, limit)
    except Refusal as refusal:
        raise refuse(str(refusal)) from None
    attrs.update(chosen, dt_used=stepped.dt, n_steps=int(stepped.out_steps[-1]))
    within = stepped.dt <= limit * (1.0 + REFUSAL_SLACK)
    if not within and not case.allow_unstable:
        raise refuse(_refusal(stepped, limits, attrs, problem))
    fraction = LOOSE_BAND_TOLERANCE if within and not problem.monotone else BAND_TOLERANCE
    # Scaled before the difference, which overflows for a band wider than the float range.
    tolerance = abs(fraction * band[1] - fraction * band[0])
    problem.warm_up(stepped)  # compiled, or loaded: not timed
    progress.start(stepped.dt, int(stepped.out_steps[-1]))
    start = time.perf_counter()
    try:
        stepped, result, found = problem.step(stepped, band, tolerance, progress)
    except Refusal as refusal:
        attrs["solve_seconds"] = time.perf_counter() - start
        raise refuse(str(refusal)) from None
    except problem.breakdowns as broken:
        attrs["solve_seconds"] = time.perf_counter() - start
        reason = f"unstable: {broken}, on the particles the flow disordered; no result"
        t = broken.t
        step = int(math.ceil(t / stepped.dt)) if math.isfinite(t) else 0
        raise RunFailure(reason, failure_record(attrs, "unstable", reason, step, t)) from None
    finally:
        progress.finish()
    attrs["solve_seconds"] = time.perf_counter() - start
    attrs.update(found, dt_used=stepped.dt, n_steps=int(stepped.out_steps[-1]), max_overshoot=result.overshoot)
    if result.failed_step:
        t = result.failed_step * stepped.dt
        what = ("produced a non-finite temperature" if not np.isfinite(result.overshoot) else
                f"left the band [{band[0]:g}, {band[1]:g}] degC by {result.overshoot:.3g} degC")
        reason = (f"unstable: {case.integrator} with dt = {stepped.dt:g} s {what}, found at "
                  f"step {result.failed_step} (t = {t:g} s); {_limit_words(case, limits)} "
                  f"{limit:.6g} s")
        raise RunFailure(reason, failure_record(attrs, "unstable", reason, result.failed_step, t))
    with np.errstate(all="ignore"):  # an overflow is reported as a non-finite value, below
        data = problem.record(case, result.states, {"status": "completed", **attrs})
    infinite = non_finite(data)
    if infinite:
        reason = (f"unstable: {', '.join(infinite)} not finite (the float range overflows with "
                  f"a band of [{band[0]:g}, {band[1]:g}] degC); a non-finite result is no result")
        raise RunFailure(reason, failure_record(attrs, "unstable", reason))
    data.data_vars.update(problem.diagnostics(case, result.states))
    data.attrs["case_seconds"] = time.perf_counter() - case_start
    return data


def _apply_dt_rule(case, problem, limit):
    """(the case with dt resolved, attributes recording the choice): dt = auto the largest step
    that divides the output times within dt_fraction of the limit and of the accuracy bounds."""
    if case.dt_rule == "auto":
        bound = min(limit, min(problem.accuracy.values(), default=math.inf) / case.dt_fraction)
        return (dt_from_limit(case, bound) if math.isfinite(bound) else problem.dt_without_limit(case)), {}
    if case.dt_rule == "accurate":
        return problem.accurate(case)
    return case, {}


def with_dt(case, dt):
    """``case`` with the resolved step dt (s), as ``timestep.dt_from_limit`` gives one."""
    resolved = copy.copy(case)
    object.__setattr__(resolved, "dt", dt)
    return resolved


def _limit_words(case, limits):
    """What the limit is: the exact stability limit of the operator, or the named one that binds."""
    if "dt_limit_from" in limits:
        return f"the {limits['dt_limit_from'].replace('_', ' ')} limit"
    return f"the exact {case.integrator} stability limit"


def _growing(case, limits):
    where = (f"largest real part of its eigenvalues {limits['lambda_slowest']:.3g} s^-1; the continuum's "
             f"slowest {limits['lambda_slowest_exact']:.3g} s^-1" if "lambda_slowest" in limits else
             f"{_limit_words(case, limits)} is 0")
    return f"refused: the operator has a mode that does not decay ({where}), so no {case.integrator} step is stable"


def _refusal(case, limits, attrs, problem):
    estimate = attrs.get("dt_limit_monaghan_cleary", math.nan)
    estimate = f" (Monaghan-Cleary estimate {estimate:.6g} s)" if math.isfinite(estimate) else ""
    implicit = f", an implicit integrator ({', '.join(problem.implicit)})" if problem.implicit else ""
    return (f"refused: dt = {case.dt:g} s exceeds {_limit_words(case, limits)} {limits['dt_limit']:.6g} s "
            f"of this case{estimate}; use dt <= {limits['dt_limit']:.4g} s (dt = auto takes "
            f"{case.dt_fraction:g} of the limit){implicit}, or allow_unstable to run it anyway")


def non_finite(data):
    """Names of the fields and coordinates of ``data`` with a value that is not finite where the
    output grid holds one: a site (y, x) holds a value where ``x_position`` is finite (at that
    output time, where the positions are stored per time)."""
    occupied = np.isfinite(data.coords["x_position"][1])
    names = []
    for name, (dims, values, _) in {**data.data_vars, **data.coords}.items():
        values = np.asarray(values)
        if tuple(dims[-2:]) == ("y", "x"):
            sites = occupied if occupied.ndim <= values.ndim else occupied.any(axis=0)
            values = values[np.broadcast_to(sites, values.shape)]
        if not np.isfinite(values).all():
            names.append(name)
    return names
