"""One case of a scene whose material moves (``Scene.moving``): Lagrangian SPH on particles that
move with the flow (``method: sph``), or a grid scheme with advection (``method: fd``,
``advection``: muscl, weno5, or the grid sheared with the flow, comoving); docs/moving.md.

Nothing is built once for the whole run: each Runge-Kutta stage evaluates the right-hand side at
its own time (the particles' positions, or the co-moving grid's strain), through the integrator
record's Butcher tableau (``integrators.runge_kutta``). dt is given, or ``auto``: the largest step
that divides every output time and is at most ``dt_fraction`` of the stability limit and at most
``timestep.MAX_STRAIN_PER_STEP`` of strain where the layout moves. The stability limits:
- SPH: the operator frozen at strains 0 .. 1/2 (``moving_particles.STABILITY_STRAINS``; a sheared
  lattice repeats at every integer strain, and its mirror image at strain -s is the lattice at
  1 - s, so 0 .. 1/2 spans every layout), the smallest of their explicit limits; SPH has no CFL
  limit, since the particles move exactly;
- the grid: the advective CFL limit of its scheme (the co-moving grid has none) and the diffusive
  limit of the central differences (at the strain of t_end on the co-moving grid, whose
  coefficients grow with it).
The fields are stored on the lattice of the plates, (time, y, x): a particle is put at the column
nearest its position (a row moves rigidly, so no two particles of a row share one), and
``x_position`` says where it was; errors are taken at the particles' own positions.

Every moving problem (``moving_particles.Lagrangian``, ``grid_problems.Grid``,
``carried_particles.FlowParticles``, ``grid_problems.BoxGrid``, ``spectral_problem.BoxSpectral``;
``solver.problem_kind`` picks one and imports its module alone) is a problem of the one case driver
(``driver.drive``, which writes the checks, records and timings) and gives the Runge-Kutta
stepping (``Stepped``, here with what else they share) what it needs: the unknowns' start ``u0``,
the right-hand side ``f(t, u, out)``, where the unknowns are at time t (``positions``), their
lattice ``row``, whether the scheme keeps the maximum principle exactly (``monotone``), the
stability ``limits``, the ``accuracy`` bounds of dt and its ``counts`` (particles, neighbours).
"""
import math

import numpy as np

from ..files.netcdf import CaseData
from ..stepping.integrators import INTEGRATORS
from ..stepping.runge_kutta import runge_kutta
from ..stepping.timestep import dt_from_limit
from . import reference
from .driver import Refusal, with_dt

# dt = accurate (``_accurate``): a step's time error at most this fraction of the space error, found
# within this many halvings of the largest stable step.
TIME_ERROR_FRACTION = 0.01
MAX_HALVINGS = 12


def _accurate(case, scene, problem, stepped, band, tolerance, progress):
    """dt = accurate on a moving scene: (the case with dt, its run, attributes). From the largest
    stable step that divides the output times (``stepped``), the step is halved until the time
    error of a run, estimated by step doubling on the case itself (Richardson: its difference from
    the run at half the step times 2^p / (2^p - 1), p the integrator's order), is at most
    TIME_ERROR_FRACTION of the space error (the finer run's error against the exact solution or
    reference) at every output time. A run that leaves the band counts as too coarse."""
    exact_at, _ = _exact(case, scene)
    order = INTEGRATORS[case.integrator].order
    amplitude = abs(case.Ti - scene.held_temperature(case))

    def run(trial):
        return problem.integrate(case.integrator, trial.dt, trial.out_steps, band, tolerance, progress)

    def space_errors(result):
        return np.array([np.abs(problem.values(state) - exact_at(k, t, *problem.positions(t, state))).max()
                         for k, (t, state) in enumerate(zip(case.times, result.states))]) / amplitude

    coarse, runs = run(stepped), 1
    time_error = space_error = np.full(len(case.times), np.nan)
    for _ in range(MAX_HALVINGS):
        finer = with_dt(stepped, stepped.dt / 2.0)
        fine = run(finer)
        runs += 1
        if not coarse.failed_step and not fine.failed_step:
            difference = np.array([np.abs(problem.values(a) - problem.values(b)).max()
                                   for a, b in zip(coarse.states, fine.states)]) / amplitude
            time_error = difference * 2.0**order / (2.0**order - 1.0)
            space_error = space_errors(fine)
            if np.all(time_error <= TIME_ERROR_FRACTION * space_error):
                break
        stepped, coarse = finer, fine
    else:
        raise Refusal(f"refused: dt = 'accurate' found no step down to {stepped.dt:g} s whose time error "
                      f"(step doubling) stays below {TIME_ERROR_FRACTION:g} of the space error (last: "
                      f"{np.nanmax(time_error):.3g} against {np.nanmin(space_error):.3g} of Ti - Tb); give dt")
    return stepped, coarse, {"dt_accurate_runs": runs, "dt_accurate_time_error": time_error * 100.0,
                             "dt_accurate_space_error": space_error * 100.0}


def dt_limits(limits):
    """The stability limits (s) as attributes: ``dt_limit`` the smallest, with the one that binds."""
    reason, value = min(limits.items(), key=lambda item: item[1])
    return {**{f"dt_limit_{name}": v for name, v in limits.items()}, "dt_limit": value,
            "dt_limit_from": reason}


class Breakdown(ArithmeticError):
    """A step's method broke down on the particles the flow has disordered (``t``: when, s)."""

    def __init__(self, message, t):
        super().__init__(message)
        self.t = t


class Stepped:
    """What the problems stepped by ``integrators.runge_kutta`` share, as problems of
    ``driver.drive``: ``f(t, u, out)`` from ``u0``, the band check on the first ``checked``
    unknowns (None: all), an ``after_step`` tool (None: none), dt = accurate by step doubling
    (``_accurate``), the temperatures and positions of the unknowns in a state, no diagnostics."""

    checked = None
    after_step = None
    implicit = ()  # every stage at its own time: Runge-Kutta schemes only
    breakdowns = (Breakdown,)  # a particle method adds its own (heat.SingularMoments)

    @staticmethod
    def load():
        """Nothing to load before the build: the right-hand sides load with their first call."""

    @property
    def attrs(self):
        """The attributes of the problem: h (none on a grid), the Peclet number, the counts."""
        return {"h": self.case.h if self.case.method == "sph" else np.nan,
                "peclet": self.scene.peclet(self.case), **self.counts}

    def accurate(self, case):
        """dt = accurate starts from the largest stable step; ``step`` halves it (``_accurate``)."""
        limit = self.limits["dt_limit"]
        return (dt_from_limit(case, limit) if math.isfinite(limit) else self.dt_without_limit(case)), {}

    def dt_without_limit(self, case):
        """Where nothing limits dt (the spectral method's integrating factor without flow): the
        output times' largest common step."""
        return with_dt(case, case.output_step_unit)

    def warm_up(self, stepped):
        """One step of the stepping: its loops compiled, or loaded from the cache, before it is
        timed (a cold cache's compilation is no stepping)."""
        runge_kutta("euler", self.f, self.u0, 0.0, 0.0, [1], checked=self.checked)

    def step(self, stepped, band, tolerance, progress):
        """The run of ``stepped`` (for dt = accurate, the search's: ``_accurate``)."""
        if self.case.dt_rule == "accurate":
            return _accurate(self.case, self.scene, self, stepped, band, tolerance, progress)
        return stepped, self.integrate(self.case.integrator, stepped.dt, stepped.out_steps, band, tolerance,
                                       progress), {}

    def record(self, case, states, attrs):
        """The file content of a completed run (``_result``)."""
        return _result(case, self.scene, self, states, attrs)

    def integrate(self, integrator, dt, out_steps, band, tolerance, progress):
        """The run to the steps ``out_steps`` of dt (``integrators.Integration``)."""
        return runge_kutta(integrator, self.f, self.u0, 0.0, dt, out_steps, band, tolerance, progress,
                           self.checked, self.after_step)

    def values(self, state):
        """The unknowns' temperatures in ``state``."""
        return state if self.checked is None else state[:self.checked]

    def slots(self, x):
        """The output grid's column of each unknown (its row is ``row``): the column nearest its
        position x (cm), as the channel's rows move rigidly."""
        return np.mod(np.floor(x / self.dx + 0.5).astype(np.int64), self.nx)

    def diagnostics(self, case, states):
        """Extra series over the output times ({name: (dims, values, attrs)}); none."""
        return {}


class BoxLattice(Stepped):
    """What the cellular box's problems share: the n x n lattice of the periodic box [0, L)^2
    (unknown p = j n + i at (i dx, j dx)), stored at the site each unknown started from, no walls."""

    wall_rows = ()

    def __init__(self, case, scene):
        self.case, self.scene = case, scene
        n = case.n
        self.n, self.dx, self.L = n, case.dx, scene.box(case)
        self.row, self.column = np.divmod(np.arange(n * n), n)
        self.x0, self.y0 = self.column * self.dx, self.row * self.dx
        self.rate = scene.motion(case).rate

    def slots(self, x):
        return self.column

    def positions(self, t, state):
        return self.x0, self.y0


def _result(case, scene, problem, states, attrs):
    """Fields on (time, y, x) over the output lattice (the channel's: the plates' lattice, its
    walls at Tb; the cellular box's: each particle at the lattice site it started from), NaN where
    nothing was computed; errors over the evolving unknowns at their own positions, in percent of
    the amplitude Ti - Tb; attributes."""
    nx, ny, period = scene.columns(case), scene.ny(case), scene.extent(case)[0]
    shape = (len(case.times), ny, nx)
    T = np.full(shape, float(scene.held_temperature(case)))
    T_exact, px, py = np.full(shape, np.nan), np.full(shape, np.nan), np.full(shape, np.nan)
    wall_x = np.arange(nx) * case.dx
    amplitude = case.Ti - scene.held_temperature(case)
    exact_at, measured_against = _exact(case, scene)
    attrs.update(measured_against)
    centre, largest, rms = [], [], []
    for k, t in enumerate(case.times):
        x, y = problem.positions(t, states[k])
        values = problem.values(states[k])
        exact = exact_at(k, t, x, y)
        column = problem.slots(x)
        T[k, problem.row, column] = values
        T_exact[k, problem.row, column] = exact
        px[k, problem.row, column] = x
        py[k, problem.row, column] = y
        for wall in problem.wall_rows:  # the plates' rows move rigidly: at their own positions
            shift = np.mod(wall_x + scene.velocity(case, wall * case.dx) * t, period)
            wall_column = np.mod(np.floor(shift / case.dx + 0.5).astype(np.int64), nx)
            wall_y = np.full(nx, wall * case.dx)
            px[k, wall, wall_column] = shift
            py[k, wall, wall_column] = wall_y
            T_exact[k, wall, wall_column] = exact_at(k, t, shift, wall_y)
        error = (exact - values) / amplitude * 100.0
        centre.append(error[np.argmax(np.abs(exact - scene.held_temperature(case)))])
        largest.append(np.abs(error).max())
        rms.append(math.sqrt(float((error**2).mean())))
    dims = ("time", "y", "x")
    # Rows that move rigidly keep their height: y once per site.
    y_position = ((dims, py) if not scene.motion(case).rigid_rows else
                  (("y", "x"), np.broadcast_to((np.arange(ny) * case.dx)[:, None], (ny, nx)).copy()))
    return CaseData(
        {
            "T": (dims, T, {"long_name": "computed temperature", "units": "degree_Celsius"}),
            "T_exact": (dims, T_exact, {"long_name": f"{_REFERENCE_WORDS[scene.has_exact]} temperature",
                                        "units": "degree_Celsius"}),
            "error": (dims, (T_exact - T) / amplitude * 100.0,
                      {"long_name": "(T_exact - T) / (Ti - Tb) * 100", "units": "percent"}),
            "centre_error": ("time", np.array(centre),
                             {"long_name": "error at the unknown of the largest exact T - Tb",
                              "units": "percent"}),
            "max_abs_error": ("time", np.array(largest),
                              {"long_name": "max |error| over evolving unknowns", "units": "percent"}),
            "rms_error": ("time", np.array(rms),
                          {"long_name": "RMS error over evolving unknowns", "units": "percent"}),
        },
        {
            "time": ("time", np.array(case.times), {"units": "s", "standard_name": "time"}),
            "y": ("y", np.arange(ny) * case.dx, {"units": "cm", "long_name": "grid y"}),
            "x": ("x", wall_x, {"units": "cm", "long_name": "grid x"}),
            "x_position": (dims, px, {"units": "cm", "long_name": "particle x at each output time"}),
            "y_position": (*y_position, {"units": "cm", "long_name": "particle y"}),
        },
        attrs,
    )


# What T_exact holds: the closed form, or the converged reference of a scene without one.
_REFERENCE_WORDS = {True: "analytical", False: "reference (converged spectral)"}


def _exact(case, scene):
    """(exact(k, t, x, y), attributes): T of the scene's closed form, or of its reference
    (``reference``) at output k, at the points (cm); the attributes name the reference and its
    error estimates (none for a closed form)."""
    if scene.has_exact:
        return (lambda k, t, x, y: scene.exact(case, x, y, t)), {}
    unit = reference.for_case(case)
    held = scene.held_temperature(case)
    return (lambda k, t, x, y: held + (case.Ti - held) * unit.at(k, x, y)), unit.attributes()
