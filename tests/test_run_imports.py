"""A run imports what its scene needs and no more (docs/layout.md, "What a run imports"): in a
fresh interpreter, one small case of each kind loads its own problem's modules and none of
another's, and ``sphstudy --help`` loads no numba. Each kind also names a module it must load, so
that a misspelt name cannot pass as absent."""
import json
import subprocess
import sys

import pytest

# The modules of one kind's path, to be absent from the others' runs.
FIXED = ["sphstudy.running.fixed_problem", "sphstudy.methods.stability"]
MOVING = ["sphstudy.running.moving_solver", "sphstudy.stepping.runge_kutta"]
CHANNEL_SPH = ["sphstudy.running.moving_particles", "sphstudy.motion.heat"]
BOX_SPH = ["sphstudy.running.carried_particles", "sphstudy.motion.remedies", "sphstudy.motion.disorder",
           "scipy.spatial"]
GRID = ["sphstudy.running.grid_problems", "sphstudy.motion.advection"]
SPECTRAL = ["sphstudy.running.spectral_problem", "sphstudy.methods.spectral"]
# The moving channel's cases: a short run of the default Gaussian.
CHANNEL = dict(scene="couette", n=21, alpha=0.01, t_end=0.5, times=[0.5], dt="auto")
BOX = dict(scene="cellular", n=20, t_end=0.5, times=[0.5])

KINDS = {  # case, the modules it loads, the modules it must not load
    "plate": (dict(n=11, t_end=0.1, times=[0.1]), FIXED,
              MOVING + CHANNEL_SPH + BOX_SPH + GRID + SPECTRAL),
    "couette sph": (CHANNEL, MOVING + CHANNEL_SPH, FIXED[:1] + BOX_SPH + GRID + SPECTRAL),
    "couette weno5": (dict(CHANNEL, method="fd", advection="weno5"), MOVING + GRID,
                      FIXED + CHANNEL_SPH + BOX_SPH + SPECTRAL),
    # (its reference, computed in the process, is a spectral solution: methods.spectral)
    "cellular sph": (BOX, MOVING + BOX_SPH, FIXED[:1] + CHANNEL_SPH[:1] + GRID + SPECTRAL[:1]),
    "cellular spectral": (dict(BOX, method="spectral"), MOVING + SPECTRAL,
                          FIXED[:1] + CHANNEL_SPH + BOX_SPH + GRID),
}

SOLVED = """
import json, sys
from sphstudy.cases.case import Case
from sphstudy.running.solver import solve
solve(Case(**json.loads(sys.argv[1])))
print(json.dumps(sorted(sys.modules)))
"""


def loaded(script, *args):
    """The names in sys.modules after ``script`` ran in a fresh interpreter (its last line)."""
    result = subprocess.run([sys.executable, "-c", script, *args], capture_output=True, text=True, check=True)
    return set(json.loads(result.stdout.splitlines()[-1]))


@pytest.mark.parametrize("kind", KINDS)
def test_a_run_loads_its_own_path_only(kind):
    case, needed, foreign = KINDS[kind]
    modules = loaded(SOLVED, json.dumps(case))
    assert [name for name in foreign if name in modules] == []
    assert [name for name in needed if name not in modules] == []


def test_the_help_loads_no_numba():
    script = ("import contextlib, io, json, sys\nfrom sphstudy.cli import main\n"
              "with contextlib.redirect_stdout(io.StringIO()):\n"
              "    codes = [main(['--help']), main(['run', '--help'])]\n"
              "assert codes == [0, 0], codes\nprint(json.dumps(sorted(sys.modules)))\n")
    modules = loaded(script)
    assert "sphstudy.cases.case" in modules and "numba" not in modules
