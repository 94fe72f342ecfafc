"""The fixed scenes' problem (``FixedProblem``), run by the one case driver (``driver.drive``).

Data flow of a fixed scene: Case -> lattice and ghosts -> operator (built once) -> stability limits
(``stability.analyse``) -> dt (given, or by its rule) -> the compiled fixed-operator loop
(``integrators.integrate``) -> fields and errors.
"""
import functools
import time

import numpy as np

from ..files.netcdf import CaseData
from ..methods import stability
from ..methods.spatial import METHODS
from ..sph import neighbours
from ..stepping.accurate_step import accurate_dt
from ..stepping.integrators import implicit_integrators, integrate, warm_up
from ..stepping.timestep import dt_from_limit
from .driver import Refusal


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


class FixedProblem:
    """A fixed scene's case for ``driver.drive``: its operator built once (the build timed), its
    limits from the operator's spectrum (``stability.analyse``), dt = accurate from the operator
    (``accurate_step``), the stepping by the compiled fixed-operator loop."""

    load = staticmethod(neighbours.warm_up)
    accuracy = {}
    breakdowns = ()
    implicit = tuple(implicit_integrators())

    def __init__(self, case, scene):
        self.case, self.scene = case, scene
        self.lat, self.op, self.ghosts = METHODS[case.method].build(case)
        self.T0 = scene.initial(case, self.lat)
        self.u0 = self.T0[self.lat.interior]
        # Symmetric operators (Brookshaw's, FD) have positive pair weights: monotone.
        self.monotone = self.op.symmetric
        self.attrs = {"n_particles": self.lat.x.size, "n_interior": self.lat.interior.size,
                      "n_ghosts": self.ghosts.count, "neighbours_min": int(self.op.neighbours.min()),
                      "neighbours_max": int(self.op.neighbours.max()),
                      "neighbours_mean": float(self.op.neighbours.mean())}

    @functools.cached_property
    def limits(self):
        """The stability limits (``stability.analyse``): not part of the timed build."""
        return stability.analyse(self.op, self.lat, self.case)

    def accurate(self, case):
        inner = self.lat.interior
        exact = np.array([self.scene.exact(case, self.lat.x[inner], self.lat.y[inner], t) for t in case.times])
        step = accurate_dt(case, self.op, self.u0, exact, smallest=self.limits["dt_limit_euler"])
        if step is None:
            raise Refusal(f"refused: dt = 'accurate' found no step down to the explicit Euler limit "
                          f"{self.limits['dt_limit_euler']:.6g} s whose time error stays below the space "
                          f"error; an explicit integrator is as cheap there: give dt, or use dt = auto "
                          f"with euler")
        return case.replace(dt=step.dt), step.attributes()

    def dt_without_limit(self, case):
        return dt_from_limit(case, np.inf)  # refused: dt = auto needs a limit

    def warm_up(self, stepped):
        warm_up(self.case.integrator, self.op, self.u0, stepped.dt)

    def step(self, stepped, band, tolerance, progress):
        result = integrate(self.case.integrator, self.op, self.u0, stepped.dt, stepped.out_steps, band,
                           tolerance, progress)
        return stepped, result, {}

    def record(self, case, states, attrs):
        return _result(case, self.scene, self.lat, self.T0, states, attrs)

    def diagnostics(self, case, states):
        return {}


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
