"""What numba compiles for a plate case on an empty cache (issue 26): each loop for one signature,
no shape-error message, no threaded product for a case that runs on one thread; and the threaded
product, compiled only for large cases, gives the one-thread product's bits and loads from the
cache under a cached caller."""
import dataclasses
import json
import math
import os
import subprocess
import sys

import numba
import numpy as np
import pytest
import scipy.sparse as sp

from sphstudy import Case
from sphstudy.methods.operators import sph_method
from sphstudy.sph import spmv
from sphstudy.stepping import integrators, loops

# A plate case in a fresh process on an empty cache, printing what numba compiled: [module,
# qualified name, argument types] per function, nested calls included.
COMPILED = """import json
from numba.core import event
compiled = []
class Compiles(event.Listener):
    def on_start(self, ev):
        f = ev.data["dispatcher"].py_func
        compiled.append([f.__module__, f.__qualname__, str(ev.data["args"])])
    def on_end(self, ev):
        pass
event.register("numba:compile", Compiles())
from sphstudy import Case, run_case
run_case(Case(n=11, t_end=0.1, times=(0.1,)))
print(json.dumps(compiled))
"""


def test_observe_compiles_no_shape_error_message():
    """A row assignment (snapshots[k] = u) makes numba compile its shape-mismatch message (string
    formatting: seconds); the snapshot loop must not."""
    fresh = numba.njit(loops.observe.py_func)  # uncached: compiled here, whatever the cache holds
    snapshots = np.zeros((1, 3))
    fresh(np.ones(3), 8, np.array([8]), snapshots, 0, 0.0, 2.0, 1.0, 0.0)
    assert np.array_equal(snapshots, np.ones((1, 3)))
    assert "shape_context" not in fresh.inspect_llvm(fresh.signatures[0])


@pytest.mark.slow
def test_a_plate_case_compiles_each_loop_once(tmp_path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    result = subprocess.run([sys.executable, "-c", COMPILED], env=env, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr[-2000:]
    compiled = json.loads(result.stdout.splitlines()[-1])
    ours = [name for module, name, _ in compiled if module.startswith("sphstudy.")]
    assert {"euler", "observe", "apply", "_rows", "_stencil", "_correction"} <= set(ours)
    assert len(ours) == len(set(ours)), sorted(ours)  # one signature each
    assert "_apply_threaded" not in ours  # 1521 rows: the product runs on the calling thread
    assert not [name for _, name, _ in compiled if "shape_context" in name]


@pytest.mark.parametrize("jitter", [0.0, 0.2])
def test_threaded_product_gives_the_one_thread_bits(jitter):
    """A plan cut into blocks of rows (as a large case's is) steps to the same bits as the plan
    run on the calling thread: which loop a case compiles does not change its results."""
    op = sph_method(Case(n=41, jitter=jitter))[1]
    assert op.parts.blocks is None
    threaded = dataclasses.replace(op, parts=op.parts._replace(blocks=4))
    u0 = np.random.default_rng(5).uniform(0, 100, op.A.shape[0])
    one, blocks = (integrators.integrate("euler", o, u0, 1e-3, [3, 10]).states for o in (op, threaded))
    assert np.array_equal(one, blocks)


def test_large_plans_share_their_rows_among_threads():
    """From _THREADED_ROWS rows on, the fewest blocks of at most _BLOCK_ROWS rows, a power of two."""
    for n in (spmv._THREADED_ROWS, 4 * spmv._BLOCK_ROWS, 4 * spmv._BLOCK_ROWS + 1):
        blocks = spmv.plan(sp.identity(n, format="csr")).blocks
        assert blocks == 2 ** math.ceil(math.log2(n / spmv._BLOCK_ROWS))
    assert spmv.plan(sp.identity(spmv._THREADED_ROWS - 1, format="csr")).blocks is None


# A small plate case's operator with its plan cut into blocks of rows, as a large case's is.
THREADED = ("import dataclasses, numpy as np, sphstudy\n"
            "from sphstudy.methods.operators import sph_method\n"
            "from sphstudy.sph import spmv\n"
            "from sphstudy.stepping import integrators, loops\n"
            "op = sph_method(sphstudy.Case(n=11))[1]\n"
            "op = dataclasses.replace(op, parts=op.parts._replace(blocks=2))\n"
            "u = np.ones(op.A.shape[0])\n")


@pytest.mark.slow
def test_cached_callers_of_the_threaded_product_load_in_a_fresh_process(tmp_path):
    """The order that crashed numba (#9938), on the threaded product (which a small case no longer
    compiles): the product cached first, then an integrator compiled on top of it, then that
    integrator loaded from the cache by a third process."""
    product = THREADED + "spmv.apply(op.parts, op.b, u, np.empty_like(u))\n"
    stepping = THREADED + ("integrators.integrate('euler', op, u, 1e-4, [3])\n"
                           "print(sum(loops.euler.stats.cache_hits.values()))\n")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    hits = []
    for script in (product, stepping, stepping):
        result = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True)
        assert result.returncode == 0, result.stderr[-2000:]
        hits.append(result.stdout.strip())
    assert hits[1:] == ["0", "1"]  # compiled, then loaded from the cache
