"""The reference of a scene without a closed form (the cellular flow): one converged Fourier
spectral solution (``spectral``) per physical case, shared by every method, n and remedy that
solves the same physics, summed at each unknown's own position.

A reference is named by the spectral case at its resolution (``reference_case``: the case's
physics, method spectral, n = the N of ``spectral_rules.resolution``), so its name says what it is and
reads back as a Case. It is computed once and kept as a sealed netCDF file ``<name>.nc`` in the
folder ``SPHSTUDY_REFERENCES`` names (the workflow's ``reference`` rule writes it there before
the cases that need it run); without that folder it is computed in the process and kept for the
process' life. Its file holds the coefficients at the output times and the estimates of its own
error (``spectral.converged_error`` at ESTIMATE_POINTS random points: N against N/2, dt against
2 dt), which every case measured against it records.

Naming a reference and estimating its cost (a study's planning) take plain rules
(``spectral_rules``); the functions that solve, evaluate, write and read one import the compiled
``spectral`` themselves, so the Snakefile reads this module without numba.
"""
import functools
import os
from pathlib import Path

import numpy as np

from ..methods import spectral_rules
from ..cases.names import case_from_name
from ..files.netcdf import CHECKSUM, CaseData, verify, write_case
from .outcome import provenance
from ..scenes import SCENES

# The environment variable naming the folder of reference files.
FOLDER_VARIABLE = "SPHSTUDY_REFERENCES"
# Random points (seeded) at which a reference's error is estimated.
ESTIMATE_POINTS = 2048
ESTIMATE_SEED = 20261221


def reference_case(case):
    """The spectral case whose solution is ``case``'s reference: its physics (the scene's
    ``physics`` parameters, alpha and the output times) at the resolution ``spectral_rules.resolution``
    gives."""
    scene = SCENES[case.scene]
    L, U0, alpha, sigma0, _, _ = scene.spectral_arguments(case)
    N, _ = spectral_rules.resolution(L, U0, alpha, sigma0, case.t_end)
    return type(case)(scene=case.scene, method="spectral", n=N, alpha=case.alpha, t_end=case.t_end,
                      times=case.times, allow_large=True,
                      **{name: getattr(case, name) for name in scene.physics})


def estimated_seconds(name):
    """Rough seconds (one core) of computing the reference named ``name``: its solve and the two
    coarser solves of its error estimate."""
    case = case_from_name(name, allow_large=True)
    L, U0, *_ = SCENES[case.scene].spectral_arguments(case)
    return 1.75 * spectral_rules.estimated_seconds(L, U0, case.n, case.t_end)


def folder():
    """The folder of reference files (``FOLDER_VARIABLE``), or None."""
    named = os.environ.get(FOLDER_VARIABLE)
    return Path(named) if named else None


class Reference:
    """A loaded reference: the spectral ``solution`` (unit amplitude), its ``name``, the sha256
    of its file (None when computed in this process) and its error estimates per output time
    (``space_error``, ``time_error``: units of the amplitude)."""

    def __init__(self, name, solution, space_error, time_error, checksum=None):
        self.name, self.solution, self.checksum = name, solution, checksum
        self.space_error, self.time_error = np.asarray(space_error), np.asarray(time_error)

    def at(self, k, x, y):
        """The unit spot's reference value at output k at the points (x, y) (cm)."""
        from ..methods import spectral
        return spectral.evaluate(self.solution, k, x, y)

    def attributes(self):
        """What a case measured against it records."""
        return {"reference": self.name, "reference_sha256": self.checksum or "computed in process",
                "reference_space_error": self.space_error, "reference_time_error": self.time_error,
                "reference_error": float(max(self.space_error.max(), self.time_error.max()))}


def compute(case):
    """The Reference of ``case`` (a ``reference_case``), solved and its error estimated."""
    from ..methods import spectral
    arguments = SCENES[case.scene].spectral_arguments(case)
    solution = spectral.solve(*arguments, case.n, case.times)
    points = np.random.default_rng(ESTIMATE_SEED).uniform(0.0, arguments[0], size=(2, ESTIMATE_POINTS))
    errors = np.array(spectral.converged_error(solution, *points))
    return Reference(case.name(), solution, errors[:, 0], errors[:, 1])


def to_data(reference):
    """The file content (``io.CaseData``) of a reference: its coefficients (real and imaginary
    parts, rfft2 layout of ``spectral``) at the output times, its parameters and estimates."""
    from ..methods import spectral
    s = reference.solution
    dims = ("time", "m", "q")
    coefficients = s.coefficients
    attrs = {"title": f"sphstudy reference {reference.name}", "Conventions": "CF-1.11",
             "L": s.L, "U0": s.U0, "alpha": s.alpha, "sigma0": s.sigma0, "c0x": s.c0x, "c0y": s.c0y,
             "N": s.N, "dt": s.dt, "space_error": reference.space_error,
             "time_error": reference.time_error, **provenance()}
    return CaseData(
        {"coefficient_real": (dims, coefficients.real, {"long_name": "Fourier coefficient, real part"}),
         "coefficient_imag": (dims, coefficients.imag, {"long_name": "Fourier coefficient, imaginary part"})},
        {"time": ("time", s.times, {"units": "s", "standard_name": "time"}),
         "m": ("m", spectral.mode_numbers(s.N)[0], {"long_name": "x wave number / (2 pi / L)"}),
         "q": ("q", spectral.mode_numbers(s.N)[1], {"long_name": "y wave number / (2 pi / L), >= 0"})},
        attrs)


def read(path):
    """The Reference in the sealed file ``path`` (``io.verify`` first)."""
    import netCDF4

    from ..methods import spectral

    verify(path)
    with netCDF4.Dataset(path) as nc:
        a = nc.__dict__
        coefficients = nc["coefficient_real"][...].data + 1j * nc["coefficient_imag"][...].data
        solution = spectral.Solution(L=float(a["L"]), U0=float(a["U0"]), alpha=float(a["alpha"]),
                                     sigma0=float(a["sigma0"]), c0x=float(a["c0x"]), c0y=float(a["c0y"]),
                                     N=int(a["N"]), dt=float(a["dt"]), times=np.array(nc["time"][...]),
                                     coefficients=coefficients)
        return Reference(Path(path).stem, solution, np.atleast_1d(a["space_error"]),
                         np.atleast_1d(a["time_error"]), str(a[CHECKSUM]))


def write(reference, path):
    """Write ``reference`` to ``path`` (atomic, sealed)."""
    write_case(to_data(reference), path)


@functools.lru_cache(maxsize=4)
def for_case(case):
    """The Reference of ``case``: read from the reference folder when its file is there, else
    computed (and written there, when a folder is named)."""
    wanted = reference_case(case)
    where = folder()
    path = None if where is None else where / f"{wanted.name()}.nc"
    if path is not None and path.exists():
        return read(path)
    reference = compute(wanted)
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        write(reference, path)
        return read(path)
    return reference
