"""Planning a study and reading its table import no numerics they do not use: numba and scipy load
when a case runs, not when the Snakefile imports sphstudy, a config is read, a case is named or
costed, or a study's table is read. Each entry point is imported in a fresh interpreter."""
import ast
import subprocess
import sys

import pytest

HEAVY = ("numba", "scipy")

# The registries a case checks its names against, whose records are plain data: their compiled
# loops and SuperLU drivers are imported by the record's method that runs them; and the package's
# root, which the Snakefile imports.
LIGHT = ["sphstudy", "sphstudy.stepping.integrators", "sphstudy.stepping.amplification",
         "sphstudy.motion.grid_schemes"]
# Still heavy through modules outside the stepping, method and grid-scheme records (each imports
# numba or scipy at its top): the kernels' and the consistent moment matrices' numba forms
# (sph/kernels.py, sph/consistent.py), the scenes' imports (scenes/base.py: sph.neighbours;
# scenes/couette.py: motion.flows; scenes/disk.py: scipy.special), the cost model's spectral step
# limit (methods/spectral.py).
STILL_HEAVY = pytest.mark.xfail(strict=True, reason="kernels, consistent, scenes and spectral import "
                                                    "numba or scipy at their top")
PLANNING = ["sphstudy.methods.spatial", "sphstudy.sph.laplacians", "sphstudy.cases.case",
            "sphstudy.cases.names", "sphstudy.cases.cost", "sphstudy.study.configs",
            "sphstudy.study.table"]


def loaded_after(statement):
    """The heavy packages in sys.modules after ``statement`` in a fresh interpreter."""
    script = f"import sys\n{statement}\nprint(sorted(m for m in {HEAVY!r} if m in sys.modules))"
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr[-2000:]
    return ast.literal_eval(result.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("module", [*LIGHT, *(pytest.param(module, marks=STILL_HEAVY)
                                              for module in PLANNING)])
def test_a_planning_module_imports_no_numba_or_scipy(module):
    assert loaded_after(f"import {module}") == []


@pytest.mark.parametrize("entry", [
    pytest.param("from sphstudy.study.configs import load_study", marks=STILL_HEAVY),
    pytest.param("from sphstudy.cases.names import case_from_name; case_from_name('plate_n21_h1.28_ghost1')",
                 marks=STILL_HEAVY),
    pytest.param("import sphstudy; sphstudy.load_runs, sphstudy.load_table; "
                 "from sphstudy.study.table import load_table", marks=STILL_HEAVY)])
def test_planning_and_reading_a_table_import_no_numba_or_scipy(entry):
    assert loaded_after(entry) == []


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
