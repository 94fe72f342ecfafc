"""The cost model of a case: particles, neighbours, steps, memory and seconds, estimated from its
parameters before anything is built.

The step count is checked when a case is made (it does not depend on the machine); the memory
against the machine where the case runs (``check_memory``, called by the solver), so a config
planned on a cluster's login node is not refused for the login node's memory. The seconds group
cases into batches and size a cluster job's runtime (``batch.plan``, the Snakefile); the seconds
of one step choose a case's numba threads (``threads_for``).
"""
import math
import os

import numpy as np

from ..motion import grid_schemes
from ..common.workers import physical_memory
from ..common.parameters import CaseError, setting
from ..stepping.integrators import INTEGRATORS
from ..methods import spectral_rules
from ..methods.spatial import METHODS
from ..scenes import SCENES
from ..stepping.timestep import MAX_STRAIN_PER_STEP

# More steps than this (t_end / dt) are refused unless allow_large: days of stepping.
MAX_STEPS = 1e8
# Never more steps than this, allowed or not: step numbers must be exact in a float64 (2^53).
STEP_COUNT_LIMIT = 2.0**53
# Memory estimate: bytes per particle pair while the operator is assembled (two int64 indices and
# five float64 arrays: offsets, distance, kernel derivative, weight), and per output field value
# (T, T_exact and error, float64 each).
BYTES_PER_PAIR = 2 * 8 + 5 * 8
BYTES_PER_FIELD_VALUE = 3 * 8
# The five-point operator's spectral radius is 8 alpha / dx^2; it stands for SPH's in the step
# count estimate of a dt rule (the exact limit is only known once the operator is built). The grid
# schemes of a moving scene have their limits in closed form (``grid_schemes``), which are used.
SPECTRAL_RADIUS_DX2_OVER_ALPHA = 8.0
# Seconds of one case in one warm process; coarse, only for grouping and cluster resources.
_FIXED_SECONDS = 0.02  # per case: file write, series set-up
_PER_PARTICLE_SECONDS = 2e-5  # build, eigenvalues, exact series, errors
_PER_UPDATE_SECONDS = 2.5e-10  # one particle-neighbour product term of one right-hand side
_ACCURATE_SEARCH_PER_PARTICLE = 3e-4  # dt = 'accurate': expm_multiply's reference and candidates
# Lagrangian SPH on a moving scene is stepped by a Python loop over stages
# (``runge_kutta``), each recomputing the weights where the particles are: per stage,
# the loop's fixed cost, and per particle-neighbour term, by how the pairs are found (the
# channel's rigid rows; a neighbour list where the flow disorders the particles), each many times
# a fixed operator's product term. Coarse, from solve_seconds / n_steps of Couette cases at
# n = 21 .. 81 on two shared cores, and of the cellular study's (docs/measured/cellular.md). The
# moving grids' stages cost about their product terms (docs/measured/couette.md), as the fixed
# scenes' steps do.
_STEPPED_STAGE_SECONDS = 5e-5
_STEPPED_UPDATE_SECONDS = {"rows": 5e-9, "pairs": 2e-8}
# A case's steps are shared among numba's threads only from this estimated time per step on
# (docs/measured/threads.md): on cores shared with other work a shorter step loses a scheduler
# time slice at many of its barriers, and runs slower on two threads than on one.
THREADED_STEP_SECONDS = 5e-3
# Steps assumed for dt = 'accurate' in the seconds estimate: a tenth of the output interval.
_ACCURATE_STEPS_PER_OUTPUT_UNIT = 10


def particle_count_estimate(case):
    """Real particles (``Scene.particle_estimate``), ghosts excluded."""
    return SCENES[case.scene].particle_estimate(case)


def neighbours_estimate(case):
    """Neighbours of an interior particle (the method record's estimate)."""
    return METHODS[case.method].neighbours(case)


def memory_estimate(case):
    """Bytes of the operator's assembly and the output fields."""
    particles = particle_count_estimate(case)
    pairs = particles * neighbours_estimate(case)
    return pairs * BYTES_PER_PAIR + len(case.times) * particles * BYTES_PER_FIELD_VALUE


def steps_estimate(case):
    """(steps to t_end, how they were counted): t_end / dt, or for a dt rule t_end over the step
    it takes (``rule_step``)."""
    if case.dt_rule is None:
        return case.t_end / case.dt, "t_end / dt ="
    return case.t_end / rule_step(case), "about"


def rule_step(case):
    """The step (s) a dt rule takes, from the limits that bind it: dt = auto, dt_fraction of the
    integrator's stability limit; accurate, down to Euler's limit; where the layout moves, at
    most MAX_STRAIN_PER_STEP of strain a step.

    The stability limit is the method's own where it is known before anything is built: on the
    grid of a moving scene whose rows move rigidly (``grid_problems.Grid``), the central
    diffusion's at the strain of t_end on the co-moving grid (``grid_schemes.diffusive_limit``: radius
    alpha (8 + 4 s^2 + 2 s) / dx^2), the Eulerian grid's also its advective CFL limit; on the grid
    and the modes of a box whose flow disorders particles (``grid_problems.BoxGrid``,
    ``spectral_problem.BoxSpectral``), their advective limits at the flow's largest speed (the grid's with its
    diffusion's; the modes' without flow, the output times' common step); elsewhere an operator of
    radius 8 alpha / dx^2 (SPH's is only known once its operator is built)."""
    scene = SCENES[case.scene]
    rate = scene.shear_rate(case) if scene.moving else 0.0
    integrator = INTEGRATORS[case.integrator if case.dt_rule == "auto" else "euler"]
    fraction = case.dt_fraction if case.dt_rule == "auto" else 1.0
    grid = scene.moving and not scene.disorders and case.method == "fd"  # the channel's grid
    box = scene.moving and scene.disorders and case.method != "sph"  # the box's grid or modes
    comoving = grid and case.advection == "comoving"
    eulerian = (grid and not comoving) or box
    if box and case.method == "spectral":
        limit = spectral_rules.advective_limit(scene.box(case), scene.speed(case), case.n)
        step = fraction * limit if math.isfinite(limit) else case.output_step_unit
    elif box:
        speed = scene.speed(case)
        step = fraction * min(grid_schemes.diffusive_limit(case.alpha, case.dx, 0.0, integrator.interval),
                              grid_schemes.advective_limit(speed, case.dx,
                                                           grid_schemes.ADVECTION[case.advection], speed))
    elif not grid:
        step = fraction * integrator.interval / (SPECTRAL_RADIUS_DX2_OVER_ALPHA * case.alpha / case.dx**2)
    elif comoving:
        step = fraction * grid_schemes.diffusive_limit(case.alpha, case.dx, rate * case.t_end,
                                                       integrator.interval)
    else:
        u_max = float(np.abs(scene.velocity(case, np.array([0.0, scene.extent(case)[1]]))).max())
        step = fraction * min(grid_schemes.diffusive_limit(case.alpha, case.dx, 0.0, integrator.interval),
                              grid_schemes.advective_limit(u_max, case.dx,
                                                           grid_schemes.ADVECTION[case.advection]))
    if rate > 0 and not eulerian:  # the operator follows the moving layout (timestep)
        step = min(step, MAX_STRAIN_PER_STEP / rate)
    return step


def check_steps(case):
    """Refuse (CaseError) a case over MAX_STEPS steps (unless allow_large) or over
    STEP_COUNT_LIMIT steps, with the estimate."""
    steps, how = steps_estimate(case)
    if not steps < STEP_COUNT_LIMIT:
        raise CaseError(f"<<dt>> = {case.dt!r}: {how} {steps:.3g} steps to <<t_end>> = {case.t_end!r} s; "
                        f"at most {STEP_COUNT_LIMIT:.3g} can be counted exactly")
    if steps > MAX_STEPS and not case.allow_large:
        raise CaseError(f"<<dt>> = {case.dt!r}: {how} {steps:.3g} steps to <<t_end>> = {case.t_end!r} s, "
                        f"over {MAX_STEPS:.3g}; set {setting('allow_large', True)} to run it anyway")


def usable_cores():
    """The cores this process may run on (its CPU affinity where the system says, else all)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def memory_refusal(case):
    """Why ``case`` is refused on this machine (its memory estimate exceeds the machine's and it
    does not allow_large), as CaseError template text; None when it fits."""
    memory = physical_memory()
    need = memory_estimate(case)
    if need <= memory or case.allow_large:
        return None
    return (f"<<n>> = {case.n}: needs about {need / 1e9:.3g} GB ({particle_count_estimate(case)} "
            f"particles x {neighbours_estimate(case):.0f} neighbours, {len(case.times)} output times), "
            f"more than this machine's {memory / 1e9:.3g} GB; set {setting('allow_large', True)} to run "
            "it anyway")


def step_seconds(case):
    """Rough time (s) of one step of ``case`` on one thread: one product term per particle and
    neighbour for each right-hand side the integrator evaluates."""
    updates = (particle_count_estimate(case) * (neighbours_estimate(case) + 1.0)
               * INTEGRATORS[case.integrator].rhs_per_step)
    return _PER_UPDATE_SECONDS * updates


def stepped_stage_seconds(case):
    """Rough time (s) of one right-hand side of Lagrangian SPH on a moving scene, stepped stage by
    stage in Python; None for the other cases, whose steps cost their product terms
    (``step_seconds``)."""
    scene = SCENES[case.scene]
    if not (scene.moving and case.method == "sph"):
        return None
    updates = particle_count_estimate(case) * (neighbours_estimate(case) + 1.0)
    return _STEPPED_STAGE_SECONDS + _STEPPED_UPDATE_SECONDS["pairs" if scene.disorders else "rows"] * updates


def threads_for(case, cores):
    """numba threads for ``case`` given ``cores``: all of them only when a step is estimated to
    take THREADED_STEP_SECONDS or more, otherwise one (cases in parallel are the better unit)."""
    return cores if step_seconds(case) >= THREADED_STEP_SECONDS else 1


def estimated_seconds(case):
    """Rough wall time (s) of ``case`` in a warm process: fixed costs plus its steps, each of its
    product terms (``step_seconds``) or, Lagrangian SPH, of its stages (``stepped_stage_seconds``)."""
    particles = particle_count_estimate(case)
    steps = steps_estimate(case)[0]
    if case.dt_rule == "accurate":
        steps = case.t_end * _ACCURATE_STEPS_PER_OUTPUT_UNIT / case.output_step_unit
    search = _ACCURATE_SEARCH_PER_PARTICLE * particles if case.dt_rule == "accurate" else 0.0
    stage = stepped_stage_seconds(case)
    step = step_seconds(case) if stage is None else INTEGRATORS[case.integrator].rhs_per_step * stage
    return _FIXED_SECONDS + _PER_PARTICLE_SECONDS * particles + steps * step + search
