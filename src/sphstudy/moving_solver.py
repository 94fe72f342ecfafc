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

Both kinds of problem (``Lagrangian``, ``Grid``) give the stepping what it needs: the unknowns'
start ``u0``, the right-hand side ``f(t, u, out)``, where the unknowns are at time t
(``positions``), their lattice ``row``, whether the scheme keeps the maximum principle exactly
(``monotone``), the stability ``limits``, the ``accuracy`` bounds of dt and attributes.
"""
import functools
import math
import time

import numpy as np
import scipy.linalg

from . import advection, moving, nonsymmetric, stability
from .integrators import INTEGRATORS, runge_kutta
from .io import CaseData
from .kernels import KERNELS
from .operator import fold, restrict
from .outcome import RunFailure, case_attributes, failure_record, provenance
from .particles import Lattice, no_ghosts
from .laplacians import LAPLACIANS
from .scenes import SCENES
from .timestep import MAX_STRAIN_PER_STEP, dt_from_limit

# The frozen operator's stability limit is sampled at these strains (see the module doc).
STABILITY_STRAINS = np.linspace(0.0, 0.5, 6)
# The frozen operators' spectra are taken on a periodic patch of the channel, this many rows wall to
# wall and at least this many columns, with the case's kernel, h/dx and Laplacian: their fastest
# modes are a few spacings long, so the patch's spectrum edge is the channel's (tested to within
# 1 %), and its every eigenvalue comes from a dense solver.
PATCH_ROWS = 21
PATCH_COLUMNS = 24
# Band tolerances as for the fixed scenes (solver): tight for the monotone schemes (Brookshaw's
# positive pair weights, MUSCL's limiter), loose for those that may overshoot legally.
BAND_TOLERANCE = 1e-9
LOOSE_BAND_TOLERANCE = 10.0


def solve(case, progress):
    """The content (``io.CaseData``) of a moving case; see the module doc. Raises RunFailure when
    dt exceeds its limit (status "refused") or the run leaves the band (status "unstable")."""
    case_start = time.perf_counter()
    scene = SCENES[case.scene]
    start = time.perf_counter()
    problem = (Lagrangian if case.method == "sph" else Grid)(case, scene)
    build_seconds = time.perf_counter() - start
    limits = problem.limits
    attrs = {
        "title": f"sphstudy case {case.name()}",
        "Conventions": "CF-1.11",
        **case_attributes(case),
        "dx": case.dx,
        "h": case.h if case.method == "sph" else np.nan,
        "peclet": scene.peclet(case),
        **problem.attrs,
        **dict(zip(("band_low", "band_high"), scene.band(case))),
        **limits,
        **problem.accuracy,
        "build_seconds": build_seconds,
        **provenance(),
    }
    # dt_fraction is a margin below the stability limit; the strain per step a bound of its own.
    bound = min(problem.accuracy.values(), default=math.inf) / case.dt_fraction
    stepped = case if case.dt_rule is None else dt_from_limit(case, min(limits["dt_limit"], bound))
    attrs["dt_used"] = stepped.dt
    attrs["n_steps"] = int(stepped.out_steps[-1])
    if stepped.dt > limits["dt_limit"] * (1.0 + 1e-12) and not case.allow_unstable:
        reason = (f"refused: dt = {stepped.dt:g} s exceeds this moving case's limit "
                  f"{limits['dt_limit']:.6g} s (the {limits['dt_limit_from'].replace('_', ' ')} limit); use dt <= "
                  f"{limits['dt_limit']:.4g} s or dt = auto")
        raise RunFailure(reason, failure_record(attrs, "refused", reason))
    band = attrs["band_low"], attrs["band_high"]
    fraction = BAND_TOLERANCE if problem.monotone else LOOSE_BAND_TOLERANCE
    tolerance = abs(fraction * band[1] - fraction * band[0])
    problem.f(0.0, problem.u0, np.empty_like(problem.u0))  # compiled, or loaded: not timed
    progress.start(stepped.dt, int(stepped.out_steps[-1]))
    start = time.perf_counter()
    try:
        result = runge_kutta(case.integrator, problem.f, problem.u0, 0.0, stepped.dt, stepped.out_steps,
                             band, tolerance, progress)
    finally:
        progress.finish()
    attrs["solve_seconds"] = time.perf_counter() - start
    attrs["max_overshoot"] = result.overshoot
    if result.failed_step:
        t = result.failed_step * stepped.dt
        reason = (f"unstable: {case.integrator} with dt = {stepped.dt:g} s left the band "
                  f"[{band[0]:g}, {band[1]:g}] degC by {result.overshoot:.3g} degC at step "
                  f"{result.failed_step} (t = {t:g} s); limit {limits['dt_limit']:.6g} s")
        raise RunFailure(reason, failure_record(attrs, "unstable", reason, result.failed_step, t))
    data = _result(case, scene, problem, result.states, {"status": "completed", **attrs})
    data.attrs["case_seconds"] = time.perf_counter() - case_start
    return data


def _dt_limits(limits):
    """The stability limits (s) as attributes: ``dt_limit`` the smallest, with the one that binds."""
    reason, value = min(limits.items(), key=lambda item: item[1])
    return {**{f"dt_limit_{name}": v for name, v in limits.items()}, "dt_limit": value,
            "dt_limit_from": reason}


class Lagrangian:
    """Lagrangian SPH: the scene's particles move with the flow; f is ``moving.ShearedRowsHeat``."""

    def __init__(self, case, scene):
        support = KERNELS[case.kernel].support(case.h)
        self.particles = scene.particles(case, support if case.ghost else 0.0)
        p = self.particles
        held = np.full(p.motion.x0.size, float(scene.held_temperature(case)))
        # The channel's rows move rigidly: the weights once per row (tested equal to the Verlet
        # list's right-hand side, moving.MovingHeat, which moving particles off such rows need).
        self.heat = moving.ShearedRowsHeat(p.motion, p.nx, p.evolving, held, case.laplacian,
                                           case.kernel, case.h, p.volume, case.alpha)
        x, y = p.motion.positions(0.0)
        self.u0 = scene.initial(case, x[p.evolving], y[p.evolving])
        self.f = self.heat
        self.row, self.column = p.row[p.evolving], p.column[p.evolving]
        self.monotone = case.laplacian == "brookshaw"
        rate = scene.shear_rate(case)
        # The frozen operators' eigenvalues scale as alpha / dx^2 (their weights do): the limit of
        # a patch of unit spacing and diffusivity, once per kernel, Laplacian, h/dx and integrator.
        unit = frozen_limit(scene, case.kernel, case.laplacian, case.h_over_dx, case.ghost,
                            case.integrator, rate > 0)
        self.limits = _dt_limits({"frozen_operator": unit * case.dx**2 / case.alpha})
        self.accuracy = {"dt_strain_per_step": MAX_STRAIN_PER_STEP / rate} if rate else {}
        needed = np.zeros(x.size, bool)
        needed[p.evolving] = True
        within = moving.periodic_pairs(x, y, p.motion.Lx, support * (1.0 - 1e-12), needed)
        counts = np.bincount(np.concatenate(within), minlength=x.size)[p.evolving]
        self.attrs = {"n_particles": p.motion.x0.size, "n_interior": p.evolving.size,
                      "n_ghosts": p.motion.x0.size - p.evolving.size - 2 * p.nx,
                      "neighbours_min": int(counts.min()), "neighbours_max": int(counts.max()),
                      "neighbours_mean": float(counts.mean()),
                      "dt_limit_monaghan_cleary": stability.monaghan_cleary_limit(case.h, case.alpha)}

    def positions(self, t):
        x, y = self.particles.motion.positions(t)
        return x[self.particles.evolving], y[self.particles.evolving]


@functools.lru_cache(maxsize=None)
def frozen_limit(scene, kernel, laplacian, h_over_dx, ghost, integrator, sheared):
    """The explicit stability limit of ``integrator`` for the operator of ``laplacian`` frozen at
    the layouts of strains STABILITY_STRAINS (only strain 0 unless ``sheared``), the smallest of
    them, on a periodic patch of the channel with dx = 1 and alpha = 1 (so in units of dx^2 / alpha;
    the module doc): every eigenvalue of each, from a dense solver."""
    support = KERNELS[kernel].support(h_over_dx)
    columns = max(PATCH_COLUMNS, math.ceil(3.0 * (1.0 + moving.DEFAULT_SKIN) * support) + 1)
    patch = scene.patch(PATCH_ROWS, columns, support if ghost else 0.0)
    return min(explicit_limit(integrator, operator(patch, strain, laplacian, kernel, h_over_dx, 1.0))
               for strain in (STABILITY_STRAINS if sheared else [0.0]))


def operator(p, t, laplacian, kernel, h, alpha):
    """The SPH operator of the moving particles ``p`` frozen at their positions of time t: A over
    the evolving ones (s^-1), assembled as the fixed scenes' (``operator.fold``, ``restrict``)."""
    x, y = p.motion.positions(t)
    needed = np.zeros(x.size, bool)
    needed[p.evolving] = True
    pi, pj = moving.periodic_pairs(x, y, p.motion.Lx, KERNELS[kernel].support(h), needed)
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


class Grid:
    """A grid scheme on the plates' lattice: the Eulerian grid with MUSCL or WENO5 advection, or
    the grid sheared with the flow (pure anisotropic diffusion: ``advection.comoving_rhs``)."""

    def __init__(self, case, scene):
        self.case, self.scene, self.nx = case, scene, scene.columns(case)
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
        self.scheme = advection.ADVECTION[case.advection]
        self.monotone = case.advection == "muscl"
        interval = INTEGRATORS[case.integrator].interval
        self.rate, self.period = scene.shear_rate(case), scene.extent(case)[0]
        strain = self.rate * case.t_end if self.comoving else 0.0
        limits = {"diffusion": advection.diffusive_limit(case.alpha, case.dx, strain, interval)}
        if not self.comoving:
            limits["cfl"] = advection.advective_limit(float(np.abs(self.u).max()), case.dx, self.scheme)
        self.limits = _dt_limits(limits)
        # The co-moving grid's operator changes with the strain, as the moving particles' does.
        self.accuracy = ({"dt_strain_per_step": MAX_STRAIN_PER_STEP / self.rate}
                         if self.comoving and self.rate else {})
        self.attrs = {"n_particles": ny * self.nx, "n_interior": (ny - 2) * self.nx, "n_ghosts": 0,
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

    def positions(self, t):
        y = self.row * self.case.dx
        x = self.column * self.case.dx
        if self.comoving:  # the grid's rows move with the flow
            x = np.mod(x + self.scene.velocity(self.case, y) * t, self.period)
        return x, y


def _result(case, scene, problem, states, attrs):
    """Fields on (time, y, x) over the plates' lattice (the walls at Tb), errors over the evolving
    unknowns at their own positions, attributes."""
    nx, period = scene.columns(case), scene.extent(case)[0]
    shape = (len(case.times), case.n, nx)
    T = np.full(shape, float(scene.held_temperature(case)))
    T_exact, px = np.empty(shape), np.empty(shape)
    wall_x = np.arange(nx) * case.dx
    centre, largest, rms = [], [], []
    for k, t in enumerate(case.times):
        x, y = problem.positions(t)
        exact = scene.exact(case, x, y, t)
        column = np.mod(np.floor(x / case.dx + 0.5).astype(np.int64), nx)
        T[k, problem.row, column] = states[k]
        T_exact[k, problem.row, column] = exact
        px[k, problem.row, column] = x
        for wall in (0, case.n - 1):  # the plates' rows move rigidly: at their own positions
            shift = np.mod(wall_x + scene.velocity(case, wall * case.dx) * t, period)
            wall_column = np.mod(np.floor(shift / case.dx + 0.5).astype(np.int64), nx)
            px[k, wall, wall_column] = shift
            T_exact[k, wall, wall_column] = scene.exact(case, shift, np.full(nx, wall * case.dx), t)
        error = (exact - states[k]) / case.Ti * 100.0
        centre.append(error[np.argmax(np.abs(exact - scene.held_temperature(case)))])
        largest.append(np.abs(error).max())
        rms.append(math.sqrt(float((error**2).mean())))
    py = np.broadcast_to((np.arange(case.n) * case.dx)[:, None], (case.n, nx))
    dims = ("time", "y", "x")
    return CaseData(
        {
            "T": (dims, T, {"long_name": "computed temperature", "units": "degree_Celsius"}),
            "T_exact": (dims, T_exact, {"long_name": "analytical temperature", "units": "degree_Celsius"}),
            "error": (dims, (T_exact - T) / case.Ti * 100.0,
                      {"long_name": "(T_exact - T) / Ti * 100", "units": "percent"}),
            "centre_error": ("time", np.array(centre),
                             {"long_name": "error at the particle of the largest exact T - Tb",
                              "units": "percent"}),
            "max_abs_error": ("time", np.array(largest),
                              {"long_name": "max |error| over evolving particles", "units": "percent"}),
            "rms_error": ("time", np.array(rms),
                          {"long_name": "RMS error over evolving particles", "units": "percent"}),
        },
        {
            "time": ("time", np.array(case.times), {"units": "s", "standard_name": "time"}),
            "y": ("y", np.arange(case.n) * case.dx, {"units": "cm", "long_name": "grid y"}),
            "x": ("x", wall_x, {"units": "cm", "long_name": "grid x"}),
            "x_position": (dims, px, {"units": "cm", "long_name": "particle x at each output time"}),
            "y_position": (("y", "x"), np.array(py), {"units": "cm", "long_name": "particle y"}),
        },
        attrs,
    )
