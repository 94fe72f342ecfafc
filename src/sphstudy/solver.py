"""``run_case``: one case from particles to a self-describing xarray Dataset.

Data flow: Case -> lattice and ghosts -> operator (built once) -> integrator -> fields and errors.
"""
import time

import numpy as np
import xarray as xr

from . import __version__, stability
from .case import UNITS
from .integrators import integrate, warm_up
from .kernels import KERNELS
from .operator import assemble
from .particles import lattice, no_ghosts
from .provenance import run_metadata, software_versions
from .scenes import SCENES


def centre_indices(count):
    """Index (odd count) or the two indices (even count) of the middle of 0 .. count-1."""
    return [count // 2] if count % 2 else [count // 2 - 1, count // 2]


def build(case):
    """Lattice, ghosts and operator of a case; returns (lattice, ghosts, operator, build_seconds)."""
    start = time.perf_counter()
    scene, kernel = SCENES[case.scene], KERNELS[case.kernel]
    lat = lattice(case.L, case.H, case.n)
    ghosts = scene.ghosts(case, lat, kernel.support(case.h)) if case.ghost else no_ghosts()
    op = assemble(lat, ghosts, kernel, case.laplacian, case.h, case.alpha, scene.edge_temperature(case))
    return lat, ghosts, op, time.perf_counter() - start


def run_case(case):
    """Run one case to t_end; T, the exact T and the error (percent of Ti) at every output time."""
    scene = SCENES[case.scene]
    lat, ghosts, op, build_seconds = build(case)
    limits = stability.analyse(op.A, lat, case)
    T0 = scene.initial(case, lat)
    interior = lat.interior
    warm_up(case.integrator, op, T0[interior], case.dt)
    start = time.perf_counter()
    states = integrate(case.integrator, op, T0[interior], case.dt, case.out_steps)
    solve_seconds = time.perf_counter() - start

    fields = np.tile(T0, (len(case.times), 1))
    fields[:, interior] = states
    x = lat.x[: lat.nx]
    y = lat.y[:: lat.nx]
    T = fields.reshape(len(case.times), lat.ny, lat.nx)
    T_exact = np.stack([scene.exact(case, x, y, t) for t in case.times])
    error = (T_exact - T) / case.Ti * 100.0
    inside = error[:, 1:-1, 1:-1].reshape(len(case.times), -1)
    centre = error[:, centre_indices(lat.ny)][:, :, centre_indices(lat.nx)]

    field_dims = ("time", "y", "x")
    ds = xr.Dataset(
        {
            "T": (field_dims, T, {"long_name": "SPH temperature", "units": "degree_Celsius"}),
            "T_exact": (field_dims, T_exact,
                        {"long_name": "analytical temperature", "units": "degree_Celsius"}),
            "error": (field_dims, error, {"long_name": "(T_exact - T) / Ti * 100", "units": "percent"}),
            "centre_error": ("time", centre.mean(axis=(1, 2)),
                             {"long_name": "error at the plate centre", "units": "percent"}),
            "max_abs_error": ("time", np.abs(inside).max(axis=1),
                              {"long_name": "max |error| over interior particles", "units": "percent"}),
            "rms_error": ("time", np.sqrt((inside**2).mean(axis=1)),
                          {"long_name": "RMS error over interior particles", "units": "percent"}),
        },
        coords={
            "time": ("time", np.array(case.times), {"units": "s", "standard_name": "time"}),
            "y": ("y", y, {"units": "cm", "long_name": "y position"}),
            "x": ("x", x, {"units": "cm", "long_name": "x position"}),
        },
    )
    ds.attrs = {
        "title": f"sphstudy case {case.name()}",
        "Conventions": "CF-1.11",
        "status": "completed",
        **case_attributes(case),
        "dx": case.dx,
        "h": case.h,
        "n_particles": lat.x.size,
        "n_interior": interior.size,
        "n_ghosts": ghosts.count,
        "neighbours_min": int(op.neighbours.min()),
        "neighbours_max": int(op.neighbours.max()),
        "neighbours_mean": float(op.neighbours.mean()),
        "n_steps": int(case.out_steps[-1]),
        **limits,
        "build_seconds": build_seconds,
        "solve_seconds": solve_seconds,
        "sphstudy_version": __version__,
        **software_versions(),
        **run_metadata(),
    }
    return ds


def case_attributes(case):
    """The case parameters as netCDF attributes (booleans as 0/1, times as an array)."""
    attrs = {}
    for name, value in case.parameters().items():
        attrs[name] = int(value) if isinstance(value, bool) else (
            np.array(value) if isinstance(value, tuple) else value)
    attrs["units_of_parameters"] = ", ".join(f"{k}: {v}" for k, v in UNITS.items())
    return attrs
