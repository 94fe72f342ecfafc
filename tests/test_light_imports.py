"""Planning a study and reading its table import no numerics they do not use: numba and scipy load
when a case runs, not when the Snakefile imports sphstudy, a config is read, a case is named or
costed, or a study's table is read. Each entry point is imported in a fresh interpreter."""
import ast
import subprocess
import sys
from pathlib import Path

import pytest

HEAVY = ("numba", "scipy")

# The records a case is checked against and the modules that plan a study and read its table: their
# compiled loops, SuperLU drivers and Bessel functions are imported by the function that runs them;
# and the package's root, which the Snakefile imports.
LIGHT = ["sphstudy", "sphstudy.stepping.integrators", "sphstudy.stepping.amplification",
         "sphstudy.motion.grid_schemes", "sphstudy.sph.kernels", "sphstudy.methods.spatial",
         "sphstudy.methods.spectral_rules", "sphstudy.sph.laplacians", "sphstudy.scenes",
         "sphstudy.cases.case", "sphstudy.cases.names", "sphstudy.cases.cost",
         "sphstudy.running.batch", "sphstudy.running.reference", "sphstudy.study.configs",
         "sphstudy.study.table"]


def loaded_after(statement):
    """The heavy packages in sys.modules after ``statement`` in a fresh interpreter."""
    script = f"import sys\n{statement}\nprint(sorted(m for m in {HEAVY!r} if m in sys.modules))"
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr[-2000:]
    return ast.literal_eval(result.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("module", LIGHT)
def test_a_planning_module_imports_no_numba_or_scipy(module):
    assert loaded_after(f"import {module}") == []


@pytest.mark.parametrize("entry", [
    "from sphstudy.study.configs import load_study",
    "from sphstudy.cases.names import case_from_name; case_from_name('plate_n21_h1.28_ghost1')",
    "import sphstudy; sphstudy.load_runs, sphstudy.load_table; from sphstudy.study.table import load_table"])
def test_planning_and_reading_a_table_import_no_numba_or_scipy(entry):
    assert loaded_after(entry) == []


PARAMS = Path(__file__).parents[1] / "params"
# A cellular study of every method, whose cases are measured against a spectral reference.
CELLULAR = {"name": "light", "fixed": {"scene": "cellular", "t_end": 1.0, "times": [1.0]},
            "grids": [{"method": ["sph", "fd", "spectral"], "n": [32]}]}


def planning(config):
    """What the Snakefile does before any job: the study, its cases' references, its batches."""
    return ("from sphstudy.study.configs import load_study\n"
            "from sphstudy.running import batch, reference\n"
            "from sphstudy.scenes import SCENES\n"
            f"study = load_study({config!r})\n"
            "assert study.cases\n"
            "[reference.reference_case(c).name() for c in study.cases if not SCENES[c.scene].has_exact]\n"
            "batch.plan(study.cases)")


@pytest.mark.parametrize("config", [str(PARAMS / "study.yaml"), str(PARAMS / "couette_h.yaml"), CELLULAR])
def test_planning_a_study_imports_no_numba_or_scipy(config):
    """The default study, a Couette study and a cellular study of every method, planned as the
    Snakefile plans them, load neither."""
    assert loaded_after(planning(config)) == []


@pytest.mark.parametrize("config", [str(PARAMS / "couette.yaml"), str(PARAMS / "disk.yaml"),
                                    {"name": "c", "grids": [{"laplacian": ["consistent"], "n": [21]}]}])
def test_planning_a_consistent_case_runs_its_moment_test_without_numba(config):
    """A consistent-Laplacian case's check runs the one moment test (``moment_cholesky``) on the
    lattice, uncompiled, so its config plans without numba (before, it loaded numba and scipy), and
    the case is still checked by it: an h/dx just above sqrt(2) / support factor is refused, its
    diagonal neighbours' weight too small to condition the fit, and one a little above is not."""
    statement = (planning(config) + "\n"
                 "from sphstudy.cases.case import Case\n"
                 "from sphstudy.common.parameters import CaseError\n"
                 "Case(laplacian='consistent', h_over_dx=2**0.5 / 2 * 1.01)\n"
                 "try:\n"
                 "    Case(laplacian='consistent', h_over_dx=2**0.5 / 2 * (1 + 1e-9))\n"
                 "    raise SystemExit('not refused')\n"
                 "except CaseError:\n"
                 "    pass")
    assert loaded_after(statement) == []


@pytest.mark.slow
def test_a_record_loads_its_implementation_when_a_case_runs():
    """Reading the integrator and grid-scheme records leaves numba and scipy out; running a case by
    them brings them in, and the case runs: an explicit and an implicit scheme agree with the
    plate's exact solution."""
    statement = (
        "from sphstudy.stepping.integrators import INTEGRATORS\n"
        "from sphstudy.motion.grid_schemes import ADVECTION\n"
        "assert not {'numba', 'scipy'} & set(sys.modules)\n"
        "import numpy as np, sphstudy\n"
        "for integrator, dt in (('euler', 0.001), ('crank_nicolson', 0.01)):\n"
        "    ds = sphstudy.run_case(sphstudy.Case(n=11, t_end=1.0, times=(1.0,), integrator=integrator, dt=dt))\n"
        "    assert ds.attrs['status'] == 'completed'\n"
        "    assert np.abs(ds.error.values).max() < 0.05 * np.abs(ds.T_exact.values).max()\n")
    assert loaded_after(statement) == list(HEAVY)
