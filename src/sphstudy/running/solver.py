"""``solve`` and ``run_case``: one case from particles to its self-describing file content (a scene
whose material moves is solved by ``moving_solver``; what follows is the fixed scenes').

Data flow: Case -> lattice and ghosts -> operator (built once) -> stability limits -> dt (given,
or by its rule) -> integrator -> fields and errors. A dt above the exact stability limit is refused
before stepping (unless the case allows it), and a run that leaves the maximum-principle band is
stopped, as is one whose fields or errors are not all finite (e.g. |Ti - Tb| near the float range
overflows: status "unstable" too, with a reason saying so); they raise ``RunFailure`` carrying a small
failure record in place of a result.
"""
import time

import numpy as np

from ..cases import cost
from . import moving_solver
from ..sph import neighbours
from ..methods import stability
from ..stepping.accurate_step import accurate_dt
from ..stepping.integrators import implicit_integrators, integrate, warm_up
from ..files.netcdf import CaseData
from ..common.jit_cache import recovering
from ..methods.operators import METHODS
from .outcome import RunFailure, case_attributes, failure_record, provenance
from ..common.parameters import CaseError
from ..common.progress import Progress
from ..scenes import SCENES
from ..stepping.timestep import dt_from_limit
from ..common.workers import use_threads

# A step leaving [min(Ti, Tb), max(Ti, Tb)] by more than this fraction of |Ti - Tb| violates the
# maximum principle beyond round-off (stable runs leave the band by a few machine epsilons).
BAND_TOLERANCE = 1e-9
# A non-symmetric operator (the consistent Laplacian) keeps the maximum principle only
# approximately: with negative weights, and near the limit even without, a stable run overshoots
# (measured up to 1.25 |Ti - Tb| at 0.99 of its limit, none at 0.5; docs/consistent.md). At a dt
# within its exact limit such a run is stopped only beyond this fraction of |Ti - Tb| (or when not
# finite); above the limit (allow_unstable) the tight BAND_TOLERANCE holds, as for every symmetric one.
NONSYMMETRIC_BAND_TOLERANCE = 10.0


def centre_indices(count):
    """Index (odd count) or the two indices (even count) of the middle of 0 .. count-1."""
    return [count // 2] if count % 2 else [count // 2 - 1, count // 2]


def build(case):
    """Lattice, ghosts and operator of a case; returns (lattice, ghosts, operator, build_seconds),
    the seconds excluding the one-off load of the compiled neighbour search."""
    neighbours.warm_up()
    start = time.perf_counter()
    lat, op, ghosts = METHODS[case.method].build(case)
    return lat, ghosts, op, time.perf_counter() - start


def run_case(case, threads=None):
    """Run one case to t_end: an xarray Dataset of T, the exact T and the error (percent of Ti) at
    every output time, with the case's parameters, limits, timings and versions as attributes.
    ``threads``: numba's threads for its stepping; None, as ``sphstudy run --threads auto``: all
    this process's cores only for a case whose steps are long enough to share
    (``cost.threads_for``), else one.

    Raises RunFailure when dt exceeds the exact limit (status "refused") or the run becomes
    unstable or not finite (status "unstable").
    """
    use_threads(cost.threads_for(case, cost.usable_cores()) if threads is None else threads)
    return solve(case).to_xarray()


@recovering
def solve(case, progress=None):
    """``run_case`` without xarray: the content (``io.CaseData``) that ``write_case`` writes;
    ``progress`` (a ``progress.Progress``) follows the stepping. The attribute ``case_seconds`` is
    the wall time of the whole call (build, limits, dt rule, stepping, exact series, errors).

    Raises RunFailure when dt exceeds the exact limit (status "refused") or the run becomes
    unstable or not finite (status "unstable").
    """
    case_start = time.perf_counter()
    progress = Progress() if progress is None else progress
    too_large = cost.memory_refusal(case)
    if too_large is not None:
        reason = f"refused: {CaseError(too_large)}"
        raise RunFailure(reason, failure_record({"title": f"sphstudy case {case.name()}",
                                                 **case_attributes(case), **provenance()}, "refused", reason))
    scene = SCENES[case.scene]
    if scene.moving:
        return moving_solver.solve(case, progress)
    lat, ghosts, op, build_seconds = build(case)
    limits = stability.analyse(op, lat, case)
    T0 = scene.initial(case, lat)
    interior = lat.interior
    # An explicit limit of 0: some eigenvalue does not have a negative real part (nonsymmetric.py).
    growing = not limits["dt_limit"] > 0
    stepped, dt_record = (None, {}) if growing else _apply_dt_rule(case, scene, lat, op, T0[interior], limits)
    attrs = {
        "title": f"sphstudy case {case.name()}",
        "Conventions": "CF-1.11",
        **case_attributes(case),
        "dt_used": np.nan if stepped is None else stepped.dt,
        **dt_record,
        "dx": case.dx,
        "h": case.h,
        "n_particles": lat.x.size,
        "n_interior": lat.interior.size,
        "n_ghosts": ghosts.count,
        "neighbours_min": int(op.neighbours.min()),
        "neighbours_max": int(op.neighbours.max()),
        "neighbours_mean": float(op.neighbours.mean()),
        "n_steps": 0 if stepped is None else int(stepped.out_steps[-1]),
        # The maximum principle's band (degree_Celsius): the run must stay inside it.
        **dict(zip(("band_low", "band_high"), scene.band(case))),
        **limits,
        "build_seconds": build_seconds,
        **provenance(),
    }
    if growing:
        reason = (f"refused: the operator has a mode that does not decay (largest real part of its "
                  f"eigenvalues {limits['lambda_slowest']:.3g} s^-1; the continuum's slowest "
                  f"{limits['lambda_slowest_exact']:.3g} s^-1), so no {case.integrator} step is stable")
        raise RunFailure(reason, failure_record(attrs, "refused", reason))
    if stepped is None:
        reason = (f"refused: dt = 'accurate' found no step down to the explicit Euler limit "
                  f"{limits['dt_limit_euler']:.6g} s whose time error stays below the space error; "
                  f"an explicit integrator is as cheap there: give dt, or use dt = auto with euler")
        raise RunFailure(reason, failure_record(attrs, "refused", reason))
    if stepped.dt > limits["dt_limit"] and not case.allow_unstable:
        reason = _refusal(stepped, limits)
        raise RunFailure(reason, failure_record(attrs, "refused", reason))

    band = attrs["band_low"], attrs["band_high"]
    # Scaled before the difference, which overflows for a band wider than the float range.
    loose = stepped.dt <= limits["dt_limit"] and not op.symmetric
    fraction = NONSYMMETRIC_BAND_TOLERANCE if loose else BAND_TOLERANCE
    tolerance = abs(fraction * band[1] - fraction * band[0])
    warm_up(case.integrator, op, T0[interior], stepped.dt)
    progress.start(stepped.dt, int(stepped.out_steps[-1]))
    start = time.perf_counter()
    try:
        result = integrate(case.integrator, op, T0[interior], stepped.dt, stepped.out_steps, band,
                           tolerance, progress)
    finally:
        progress.finish()
    attrs["solve_seconds"] = time.perf_counter() - start
    attrs["max_overshoot"] = result.overshoot
    if result.failed_step:
        t = result.failed_step * stepped.dt
        what = ("a non-finite temperature" if not np.isfinite(result.overshoot) else
                f"a temperature {result.overshoot:.3g} degC outside [{band[0]:g}, {band[1]:g}] degC")
        reason = (f"unstable: {case.integrator} with dt = {stepped.dt:g} s produced {what}, found at "
                  f"step {result.failed_step} (t = {t:g} s); exact limit {limits['dt_limit']:.6g} s")
        raise RunFailure(reason, failure_record(attrs, "unstable", reason, result.failed_step, t))
    with np.errstate(all="ignore"):  # an overflow is reported as a non-finite value, below
        data = _result(case, scene, lat, T0, result.states, {"status": "completed", **attrs})
    occupied = np.isfinite(data.coords["x_position"][1])  # grid sites that hold a particle
    infinite = [name for name, (dims, values, _) in {**data.data_vars, **data.coords}.items()
                if not np.isfinite(values[..., occupied] if dims[-2:] == ("y", "x") else values).all()]
    if infinite:
        reason = (f"unstable: {', '.join(infinite)} not finite (the float range overflows with "
                  f"a band of [{band[0]:g}, {band[1]:g}] degC); a non-finite result is no result")
        raise RunFailure(reason, failure_record(attrs, "unstable", reason))
    data.attrs["case_seconds"] = time.perf_counter() - case_start
    return data


def _apply_dt_rule(case, scene, lat, op, u0, limits):
    """(the case with dt resolved, or None if its rule finds none; attributes recording the choice)."""
    if case.dt_rule == "auto":
        return dt_from_limit(case, limits["dt_limit"]), {}
    if case.dt_rule == "accurate":
        inner = lat.interior
        exact = np.array([scene.exact(case, lat.x[inner], lat.y[inner], t) for t in case.times])
        step = accurate_dt(case, op, u0, exact, smallest=limits["dt_limit_euler"])
        return (None, {}) if step is None else (case.replace(dt=step.dt), step.attributes())
    return case, {}


def _refusal(case, limits):
    return (f"refused: dt = {case.dt:g} s exceeds the exact {case.integrator} stability limit "
            f"{limits['dt_limit']:.6g} s of this case (Monaghan-Cleary estimate "
            f"{limits['dt_limit_monaghan_cleary']:.6g} s); use dt <= {limits['dt_limit']:.4g} s "
            f"(dt = auto takes {case.dt_fraction:g} of the limit), an implicit integrator "
            f"({', '.join(implicit_integrators())}), or allow_unstable to run it anyway")


def _result(case, scene, lat, T0, states, attrs):
    """The result: fields on (time, y, x) over the output grid's sites (NaN at a site without a
    particle; ``Lattice.site``), errors over the evolving particles, attributes."""
    nt = len(case.times)
    values = np.tile(T0, (nt, 1))
    values[:, lat.interior] = states
    exact = np.stack([scene.exact(case, lat.x, lat.y, t) for t in case.times])
    particle_error = (exact - values) / case.Ti * 100.0
    inside = particle_error[:, lat.interior]
    shape = (lat.ny, lat.nx)
    placed = lat.site >= 0

    def on_grid(per_particle):
        grid = np.full(per_particle.shape[:-1] + (shape[0] * shape[1],), np.nan)
        grid[..., lat.site[placed]] = per_particle[..., placed]
        return grid.reshape(per_particle.shape[:-1] + shape)

    T, T_exact, error = on_grid(values), on_grid(exact), on_grid(particle_error)
    px, py = on_grid(lat.x), on_grid(lat.y)
    centre = error[:, centre_indices(lat.ny)][:, :, centre_indices(lat.nx)]
    field_dims = ("time", "y", "x")
    return CaseData(
        {
            "T": (field_dims, T, {"long_name": "computed temperature", "units": "degree_Celsius"}),
            "T_exact": (field_dims, T_exact,
                        {"long_name": "analytical temperature", "units": "degree_Celsius"}),
            "error": (field_dims, error, {"long_name": "(T_exact - T) / Ti * 100", "units": "percent"}),
            "centre_error": ("time", centre.mean(axis=(1, 2)),
                             {"long_name": "error at the centre", "units": "percent"}),
            "max_abs_error": ("time", np.abs(inside).max(axis=1),
                              {"long_name": "max |error| over evolving particles", "units": "percent"}),
            "rms_error": ("time", np.sqrt((inside**2).mean(axis=1)),
                          {"long_name": "RMS error over evolving particles", "units": "percent"}),
        },
        {
            "time": ("time", np.array(case.times), {"units": "s", "standard_name": "time"}),
            "y": ("y", np.arange(lat.ny) * lat.dx, {"units": "cm", "long_name": "grid y"}),
            "x": ("x", np.arange(lat.nx) * lat.dx, {"units": "cm", "long_name": "grid x"}),
            "x_position": (("y", "x"), px, {"units": "cm", "long_name": "particle x (jittered)"}),
            "y_position": (("y", "x"), py, {"units": "cm", "long_name": "particle y (jittered)"}),
        },
        attrs,
    )
