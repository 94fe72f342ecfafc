"""One case of a scene whose material moves (``Scene.moving``): Lagrangian SPH on particles that
move with the flow (``method: sph``), or a grid scheme with advection (``method: fd``,
``advection``: muscl, weno5, or the grid sheared with the flow, comoving); docs/moving.md.

Nothing is built once for the whole run: each Runge-Kutta stage evaluates the right-hand side at
its own time (the particles' positions, or the co-moving grid's strain), through the integrator
record's Butcher tableau (``integrators.runge_kutta``). dt is given, or ``auto``: the largest step
that divides every output time and is at most ``dt_fraction`` of the stability limit and at most
``timestep.MAX_STRAIN_PER_STEP`` of strain where the layout moves. The stability limits:
- SPH: the operator frozen at strains 0 .. 1/2 (STABILITY_STRAINS; a sheared lattice repeats at
  every integer strain, and its mirror image at strain -s is the lattice at 1 - s, so 0 .. 1/2
  spans every layout), the smallest of their explicit limits; SPH has no CFL limit, since the
  particles move exactly;
- the grid: the advective CFL limit of its scheme (the co-moving grid has none) and the diffusive
  limit of the central differences (at the strain of t_end on the co-moving grid, whose
  coefficients grow with it).
The fields are stored on the lattice of the plates, (time, y, x): a particle is put at the column
nearest its position (a row moves rigidly, so no two particles of a row share one), and
``x_position`` says where it was; errors are taken at the particles' own positions.

Every problem here (``Lagrangian``, ``Grid``, ``FlowParticles``, ``BoxGrid``, ``BoxSpectral``) is a
problem of the one case driver (``driver.drive``, which writes the checks, records and timings) and
gives the Runge-Kutta stepping (``Stepped``) what it needs: the unknowns' start ``u0``, the
right-hand side ``f(t, u, out)``, where the unknowns are at time t (``positions``), their lattice
``row``, whether the scheme keeps the maximum principle exactly (``monotone``), the stability
``limits``, the ``accuracy`` bounds of dt and its ``counts`` (particles, neighbours).
"""
import functools
import math

import numpy as np
import scipy.linalg

from ..motion import advection, disorder, flows, grid_schemes, heat, neighbour_lists, remedies
from ..stepping import nonsymmetric
from . import reference
from ..methods import spectral, spectral_rules, stability
from ..stepping.integrators import INTEGRATORS
from ..stepping.loops import Integration
from ..stepping.runge_kutta import runge_kutta
from ..files.netcdf import CaseData
from ..common.jit_cache import stored
from ..sph.kernels import KERNELS
from ..methods.operators import fold, restrict
from .driver import Refusal, with_dt
from ..sph.particles import Lattice, no_ghosts
from ..sph.laplacians import LAPLACIANS
from ..scenes import SCENES
from ..stepping.timestep import MAX_STRAIN_PER_STEP, dt_from_limit

# The frozen operator's stability limit is sampled at these strains (see the module doc).
STABILITY_STRAINS = np.linspace(0.0, 0.5, 6)
# The frozen operators' spectra are taken on a periodic patch of the channel, this many rows wall to
# wall and at least this many columns, with the case's kernel, h/dx and Laplacian: their fastest
# modes are a few spacings long, so the patch's spectrum edge is the channel's (tested to within
# 1 %), and its every eigenvalue comes from a dense solver.
PATCH_ROWS = 21
PATCH_COLUMNS = 24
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


def _dt_limits(limits):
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
    breakdowns = (heat.SingularMoments, Breakdown)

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


class Lagrangian(Stepped):
    """Lagrangian SPH on particles whose positions are known in closed form (the scene's
    ``particles``), their neighbour search chosen by the scene's ``motion`` (``particle_heat``)."""

    def __init__(self, case, scene):
        self.case, self.scene = case, scene
        support = KERNELS[case.kernel].support(case.h)
        self.particles = scene.particles(case, support if case.ghost else 0.0)
        p = self.particles
        held = np.full(p.motion.x0.size, float(scene.held_temperature(case)))
        motion = scene.motion(case)
        self.heat = particle_heat(motion, p, held, case)
        x, y = p.motion.positions(0.0)
        self.u0 = scene.initial(case, x[p.evolving], y[p.evolving])
        self.f = self.heat
        self.row, self.column = p.row[p.evolving], p.column[p.evolving]
        self.dx, self.nx = case.dx, p.nx
        self.wall_rows = (0, case.n - 1)
        self.monotone = case.laplacian == "brookshaw"
        rate = motion.rate
        # The frozen operators' eigenvalues scale as alpha / dx^2 (their weights do): the limit of
        # a patch of unit spacing and diffusivity, once per kernel, Laplacian, h/dx, ghost, integrator
        # and whether it shears (stored on disk: jit_cache.stored).
        unit = frozen_limit(scene.name, case.kernel, case.laplacian, case.h_over_dx, case.ghost,
                            case.integrator, rate > 0)
        self.limits = _dt_limits({"frozen_operator": unit * case.dx**2 / case.alpha})
        self.accuracy = {"dt_strain_per_step": MAX_STRAIN_PER_STEP / rate} if rate else {}
        needed = np.zeros(x.size, bool)
        needed[p.evolving] = True
        within = neighbour_lists.periodic_pairs(x, y, p.motion.Lx, support * (1.0 - 1e-12), needed)
        counts = np.bincount(np.concatenate(within), minlength=x.size)[p.evolving]
        self.counts = {"n_particles": p.motion.x0.size, "n_interior": p.evolving.size,
                      "n_ghosts": p.motion.x0.size - p.evolving.size - 2 * p.nx,
                      "neighbours_min": int(counts.min()), "neighbours_max": int(counts.max()),
                      "neighbours_mean": float(counts.mean()),
                      "dt_limit_monaghan_cleary": stability.monaghan_cleary_limit(case.h, case.alpha)}

    def positions(self, t, state):
        x, y = self.particles.motion.positions(t)
        return x[self.particles.evolving], y[self.particles.evolving]


def particle_heat(motion, p, held, case):
    """The right-hand side f(t, u, out) of particles ``p`` moving by a closed-form ``motion`` (a
    scene's ``Motion``): rows that move rigidly take one stencil per row (``heat.ShearedRowsHeat``,
    no neighbour list); any other motion the pairs of a list rebuilt when the particles have moved
    far enough (``heat.MovingHeat`` over a ``neighbour_lists.DisplacementList``), which needs no
    bound from the flow. ``held``: the temperature of every particle (the held ones' are used)."""
    if motion.rigid_rows:
        return heat.ShearedRowsHeat(p.motion, p.nx, p.evolving, held, case.laplacian, case.kernel, case.h,
                                    p.volume, case.alpha)
    needed = np.zeros(p.motion.x0.size, bool)
    needed[p.evolving] = True
    pairs = neighbour_lists.DisplacementList(KERNELS[case.kernel].support(case.h), None, *motion.period, needed)
    return heat.MovingHeat(p.motion, p.evolving, held, case.laplacian, case.kernel, case.h, p.volume, case.alpha,
                           verlet=_AtTime(p.motion, pairs))


class _AtTime:
    """A displacement list asked by time, as ``heat.MovingHeat`` asks: the pairs at the closed-form
    positions of time t."""

    def __init__(self, motion, pairs):
        self.motion, self.pairs_at = motion, pairs

    def pairs(self, t):
        return self.pairs_at.pairs(*self.motion.positions(t))


@functools.lru_cache(maxsize=None)
@stored
def frozen_limit(scene, kernel, laplacian, h_over_dx, ghost, integrator, sheared):
    """The explicit stability limit of ``integrator`` for the operator of ``laplacian`` frozen at
    the layouts of strains STABILITY_STRAINS (only strain 0 unless ``sheared``), the smallest of
    them, on a periodic patch of the channel of scene ``scene`` (its name) with dx = 1 and alpha = 1
    (so in units of dx^2 / alpha; the module doc): every eigenvalue of each, from a dense solver."""
    support = KERNELS[kernel].support(h_over_dx)
    columns = max(PATCH_COLUMNS, math.ceil(3.0 * support) + 1)  # 3 supports across: the periodic search
    patch = SCENES[scene].patch(PATCH_ROWS, columns, support if ghost else 0.0)
    return min(explicit_limit(integrator, operator(patch, strain, laplacian, kernel, h_over_dx, 1.0))
               for strain in (STABILITY_STRAINS if sheared else [0.0]))


def operator(p, t, laplacian, kernel, h, alpha):
    """The SPH operator of the moving particles ``p`` frozen at their positions of time t: A over
    the evolving ones (s^-1), assembled as the fixed scenes' (``operator.fold``, ``restrict``)."""
    x, y = p.motion.positions(t)
    needed = np.zeros(x.size, bool)
    needed[p.evolving] = True
    pi, pj = neighbour_lists.periodic_pairs(x, y, p.motion.Lx, KERNELS[kernel].support(h), needed)
    # Directed pairs (evolving q, any p) in the fold's form, offsets r = x_q - x_p (minimum image).
    q_of = np.full(x.size, -1)
    q_of[p.evolving] = np.arange(p.evolving.size)
    first, second = np.concatenate([pi, pj]), np.concatenate([pj, pi])
    keep = q_of[first] >= 0
    first, second = first[keep], second[keep]
    order = np.lexsort((second, q_of[first]))
    first, second = first[order], second[order]
    rx = x[first] - x[second]
    rx -= p.motion.Lx * np.round(rx / p.motion.Lx)
    ry = y[first] - y[second]
    qi = q_of[first]
    K = LAPLACIANS[laplacian](qi, rx, ry, np.hypot(rx, ry), KERNELS[kernel], h, p.volume, alpha)
    held = np.ones(x.size, bool)
    held[p.evolving] = False
    lat = Lattice(x=x, y=y, nx=p.nx, ny=p.n, dx=p.dx, L=p.nx * p.dx, H=(p.n - 1) * p.dx, held=held,
                  site=np.full(x.size, -1))
    return restrict(lat, *fold(lat, no_ghosts(), qi, second, K), 0.0)


def explicit_limit(integrator, op):
    """The explicit stability limit (s) of ``integrator`` for the frozen operator ``op``: from
    every eigenvalue (a patch's: a dense solver)."""
    dense = op.A.toarray()
    if op.symmetric:
        return stability.dt_limit(integrator, abs(scipy.linalg.eigvalsh(dense)[0]))
    return nonsymmetric.dt_limit(integrator, scipy.linalg.eigvals(dense))


class Grid(Stepped):
    """A grid scheme on the plates' lattice: the Eulerian grid with MUSCL or WENO5 advection, or
    the grid sheared with the flow (pure anisotropic diffusion: ``advection.comoving_rhs``)."""

    def __init__(self, case, scene):
        self.case, self.scene, self.nx = case, scene, scene.columns(case)
        self.dx = case.dx
        self.wall_rows = (0, case.n - 1)
        ny = case.n
        x = np.tile(np.arange(self.nx) * case.dx, ny)
        y = np.repeat(np.arange(ny) * case.dx, self.nx)
        self.grid = scene.initial(case, x, y).reshape(ny, self.nx)
        self.grid[0] = self.grid[-1] = scene.held_temperature(case)
        self.u = scene.velocity(case, np.arange(ny) * case.dx)
        self.out = np.empty_like(self.grid)
        self.u0 = self.grid[1:-1].ravel().copy()
        self.row = np.repeat(np.arange(1, ny - 1), self.nx)
        self.column = np.tile(np.arange(self.nx), ny - 2)
        self.comoving = case.advection == "comoving"
        self.scheme = grid_schemes.ADVECTION[case.advection]
        self.monotone = case.advection == "muscl"
        interval = INTEGRATORS[case.integrator].interval
        self.rate, self.period = scene.motion(case).rate, scene.extent(case)[0]
        strain = self.rate * case.t_end if self.comoving else 0.0
        limits = {"diffusion": grid_schemes.diffusive_limit(case.alpha, case.dx, strain, interval)}
        if not self.comoving:
            limits["cfl"] = grid_schemes.advective_limit(float(np.abs(self.u).max()), case.dx, self.scheme)
        self.limits = _dt_limits(limits)
        # The co-moving grid's operator changes with the strain, as the moving particles' does.
        self.accuracy = ({"dt_strain_per_step": MAX_STRAIN_PER_STEP / self.rate}
                         if self.comoving and self.rate else {})
        self.counts = {"n_particles": ny * self.nx, "n_interior": (ny - 2) * self.nx, "n_ghosts": 0,
                      "neighbours_min": 4, "neighbours_max": 4, "neighbours_mean": 4.0,
                      "dt_limit_monaghan_cleary": np.nan}

    def f(self, t, u, out):
        self.grid[1:-1] = u.reshape(self.case.n - 2, self.nx)
        if self.comoving:
            advection.comoving_rhs(self.grid, self.rate * t, self.case.dx, self.case.alpha, self.out)
        else:
            advection.advection_diffusion_rhs(self.grid, self.u, self.case.dx, self.case.alpha,
                                              self.scheme, self.out)
        out[:] = self.out[1:-1].ravel()

    def positions(self, t, state):
        y = self.row * self.case.dx
        x = self.column * self.case.dx
        if self.comoving:  # the grid's rows move with the flow
            x = np.mod(x + self.scene.velocity(self.case, y) * t, self.period)
        return x, y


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


class FlowParticles(BoxLattice):
    """Lagrangian SPH on particles the flow carries: their positions are unknowns integrated with
    T by the same Runge-Kutta stages (``heat.FlowHeat``: every stage at its own positions, the
    pairs from a list rebuilt by the displacements), and after a step the case's remedies
    (``remedies``): a remeshing onto the lattice every ``remesh_every`` steps, a Fickian shift
    after every step. dt: the lattice operator's limit (``lattice_limit``; the particles
    disorder from there, which the band check watches) and the strain per step."""

    def __init__(self, case, scene):
        super().__init__(case, scene)
        count = self.n * self.n
        self.heat = heat.FlowHeat(case.laplacian, case.kernel, case.h, self.dx**2, case.alpha, self.L,
                                    scene.speed(case), count)
        self.f = self.heat
        self.u0 = np.concatenate([scene.initial(case, self.x0, self.y0), self.x0, self.y0])
        self.checked = count
        self.after_step = self._remedies if (case.remesh_every or case.shifting != "none") else None
        self.remeshes = self.shifts = 0
        # Brookshaw's weights are positive; a remeshing or a Taylor-corrected shift interpolates.
        self.monotone = case.laplacian == "brookshaw" and self.after_step is None
        unit = lattice_limit(case.integrator, case.kernel, case.laplacian, case.h_over_dx, self.n)
        self.limits = _dt_limits({"lattice_operator": unit * self.dx**2 / case.alpha})
        self.accuracy = {"dt_strain_per_step": MAX_STRAIN_PER_STEP / self.rate} if self.rate else {}
        neighbours = math.pi * (KERNELS[case.kernel].support(case.h) / self.dx) ** 2
        self.counts = {"n_particles": count, "n_interior": count, "n_ghosts": 0,
                      "neighbours_min": np.nan, "neighbours_max": np.nan, "neighbours_mean": neighbours,
                      "dt_limit_monaghan_cleary": stability.monaghan_cleary_limit(case.h, case.alpha)}

    def _remedies(self, step, t, state):
        """The post-step tools: remesh (the particles back on the lattice with their heat
        interpolated), else shift (moved down the concentration gradient, T Taylor-corrected)."""
        T, x, y = self.heat.split(state)
        if self.case.remesh_every and step % self.case.remesh_every == 0:
            try:
                T[:] = remedies.remesh(flows.wrap_into(x, self.L, np.empty_like(x)),
                                       flows.wrap_into(y, self.L, np.empty_like(y)), T, self.L, self.n)
            except ValueError as failed:  # the flow map no longer invertible on the lattice
                raise Breakdown(f"remeshing at t = {t:g} s: {failed}", t) from None
            x[:], y[:] = self.x0, self.y0
            self.remeshes += 1
        elif self.case.shifting == "fickian":
            wx = flows.wrap_into(x, self.L, np.empty_like(x))
            wy = flows.wrap_into(y, self.L, np.empty_like(y))
            pi, pj = self.heat.neighbours.pairs(wx, wy)
            x[:], y[:], T[:] = remedies.fickian_shift(wx, wy, T, pi, pj, self.heat.flag, self.case.h,
                                                      self.dx**2, self.L)
            self.shifts += 1

    def positions(self, t, state):
        _, x, y = self.heat.split(state)
        return (flows.wrap_into(np.array(x), self.L, np.empty(x.size)),
                flows.wrap_into(np.array(y), self.L, np.empty(y.size)))

    def diagnostics(self, case, states):
        """The particles' disorder at each output time (``disorder.disorder``), and the work of the
        neighbour list and the remedies."""
        measures = [disorder.disorder(*self.positions(0.0, state), self.L, case.kernel, case.h, self.dx**2)
                    for state in states]
        words = {"spacing_ratio": "largest over smallest nearest-neighbour spacing",
                 "moment_condition": "largest condition number of the consistent Laplacian's "
                                     "scaled moment matrices",
                 "quadratic_error": "max |L(|r|^2) - 4| / 4 of Brookshaw's Laplacian (the disorder's own error)"}
        values = {"spacing_ratio": [m.spacing_ratio for m in measures],
                  "moment_condition": [m.condition for m in measures],
                  "quadratic_error": [m.brookshaw_error for m in measures]}
        return {name: ("time", np.array(values[name]), {"long_name": words[name], "units": "1"})
                for name in words}


class BoxGrid(BoxLattice):
    """A grid scheme on the periodic box: conservative WENO5 or MUSCL fluxes of face velocities
    differenced from the stream function (so the discrete flow is exactly divergence-free), the
    five-point diffusion (``advection.periodic_advection_diffusion_rhs``), SSP-RK3."""

    def __init__(self, case, scene):
        super().__init__(case, scene)
        self.scheme = grid_schemes.ADVECTION[case.advection]
        self.u_face, self.v_face = advection.taylor_green_faces(self.n, self.L, scene.speed(case))
        self.u0 = scene.initial(case, self.x0, self.y0)
        self.grid = np.empty((self.n, self.n))
        self.out = np.empty_like(self.grid)
        self.monotone = case.advection == "muscl"
        interval = INTEGRATORS[case.integrator].interval
        self.limits = _dt_limits({
            "diffusion": grid_schemes.diffusive_limit(case.alpha, self.dx, 0.0, interval),
            "cfl": grid_schemes.advective_limit(float(np.abs(self.u_face).max()), self.dx, self.scheme,
                                                float(np.abs(self.v_face).max()))})
        self.accuracy = {}
        self.counts = {"n_particles": self.n**2, "n_interior": self.n**2, "n_ghosts": 0,
                      "neighbours_min": 4, "neighbours_max": 4, "neighbours_mean": 4.0,
                      "dt_limit_monaghan_cleary": np.nan}

    def f(self, t, u, out):
        self.grid[:] = u.reshape(self.n, self.n)
        advection.periodic_advection_diffusion_rhs(self.grid, self.u_face, self.v_face, self.dx,
                                                   self.case.alpha, self.scheme, self.out)
        out[:] = self.out.ravel()


class BoxSpectral(BoxLattice):
    """The Fourier pseudo-spectral method on the n x n modes of the periodic box (``spectral``:
    integrating factor for diffusion, RK4 for advection), the periodic, smooth limit; its values
    at the nodes. dt: RK4's limit on the advection of the highest retained wave number."""

    def __init__(self, case, scene):
        super().__init__(case, scene)
        self.u0 = scene.initial(case, self.x0, self.y0)
        self.monotone = False
        self.arguments = scene.spectral_arguments(case)
        self.held = scene.held_temperature(case)
        self.limits = _dt_limits({"cfl": spectral_rules.advective_limit(self.L, scene.speed(case), self.n)})
        self.accuracy = {}
        self.counts = {"n_particles": self.n**2, "n_interior": self.n**2, "n_ghosts": 0,
                      "neighbours_min": np.nan, "neighbours_max": np.nan, "neighbours_mean": np.nan,
                      "dt_limit_monaghan_cleary": np.nan}

    def warm_up(self, stepped):
        spectral.solve(*self.arguments, 8, [1.0], 1.0)

    def integrate(self, integrator, dt, out_steps, band, tolerance, progress):
        times = self.case.times
        solution = spectral.solve(*self.arguments, self.n, times, dt)
        amplitude = self.case.Ti - self.held
        # grid_values is indexed [i, j] (x, y): transposed to the lattice's numbering p = j n + i.
        states = np.array([self.held + amplitude * spectral.grid_values(solution, k, self.n).T.ravel()
                           for k in range(len(times))])
        excess = max(0.0, float(states.max()) - band[1], band[0] - float(states.min()))
        return Integration(states, 0, excess if np.isfinite(states).all() else np.inf)


def problem_kind(case, scene):
    """The problem (its class) of a moving case, by how its scene's material moves and the method:
    positions in closed form (the channel's rows), or carried by a velocity field (the cellular box)."""
    if scene.motion(case).carried:
        return {"sph": FlowParticles, "fd": BoxGrid, "spectral": BoxSpectral}[case.method]
    return Lagrangian if case.method == "sph" else Grid


@functools.lru_cache(maxsize=None)
@stored
def lattice_limit(integrator, kernel, laplacian, h_over_dx, n):
    """The explicit stability limit of ``integrator`` for the SPH operator of ``laplacian`` on the
    periodic n x n lattice, in units of dx^2 / alpha: the operator is a convolution there, so its
    eigenvalues are its stencil's symbol sum_o K_o (1 - exp(i k . o)) at the lattice's n x n wave
    numbers k = 2 pi m / n, every one of them (the stencil from ``laplacians``, one particle's)."""
    reach = KERNELS[kernel].support(h_over_dx)
    span = int(math.ceil(reach))
    a, b = np.meshgrid(np.arange(-span, span + 1.0), np.arange(-span, span + 1.0))
    a, b = a.ravel(), b.ravel()
    r = np.hypot(a, b)
    inside = (r > 0) & (r < reach)
    rx, ry, r = -a[inside], -b[inside], r[inside]  # r = x_q - x_p for the neighbour p = q + (a, b)
    K = LAPLACIANS[laplacian](np.zeros(r.size, np.int64), rx, ry, r, KERNELS[kernel], h_over_dx, 1.0, 1.0)
    k = 2.0 * np.pi * np.fft.fftfreq(n)
    kx, ky = np.meshgrid(k, k)
    phase = np.exp(1j * (kx.ravel()[:, None] * a[inside] + ky.ravel()[:, None] * b[inside]))
    eigenvalues = (K * (1.0 - phase)).sum(axis=1)[1:]  # k = 0 first: the constant, eigenvalue 0
    # A lattice's stencils are point-symmetric (K_o = K_-o, the consistent one's too, as every
    # particle's neighbourhood is), so the symbol is real: the limit is the spectral radius'.
    if np.abs(eigenvalues.imag).max() <= 1e-12 * np.abs(eigenvalues).max():
        return stability.dt_limit(integrator, float(np.abs(eigenvalues.real).max()))
    return nonsymmetric.dt_limit(integrator, np.unique(eigenvalues.round(12)))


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
