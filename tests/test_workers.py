"""Worker processes end with their parent (``workers``), and the thread count follows the work per
step (``cost.threads_for``)."""
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

import sphstudy
from sphstudy.cases.cost import THREADED_STEP_SECONDS, step_seconds, threads_for

# A parent that starts two workers which write their pids and then sleep far longer than the test.
_PARENT = textwrap.dedent("""
    import os, sys, time
    from pathlib import Path

    def task(k):
        Path(sys.argv[1], f"worker{k}").write_text(str(os.getpid()))
        time.sleep(600)

    if sys.argv[2] == "watched":
        from sphstudy.common.workers import in_processes
        list(in_processes(task, [0, 1], 2))
    else:  # the control: joblib's workers as they are
        from joblib import Parallel, delayed
        Parallel(n_jobs=2)(delayed(task)(k) for k in range(2))
""")


def _alive(pid):
    """Whether process ``pid`` runs (a zombie waiting for its reaper does not)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _workers_after_parent_killed(tmp_path, how, wait):
    """Start the parent with workers ``how``, SIGKILL it once both workers run, wait up to
    ``wait`` s for them to end; the pids of those still running (killed before returning)."""
    parent = subprocess.Popen([sys.executable, "-c", _PARENT, str(tmp_path), how])
    deadline = time.monotonic() + 120
    while len(list(tmp_path.glob("worker*"))) < 2 and time.monotonic() < deadline:
        time.sleep(0.1)
    pids = [int(path.read_text()) for path in tmp_path.glob("worker*")]
    parent.kill()
    parent.wait()
    assert len(pids) == 2, "the workers did not start"
    end = time.monotonic() + wait
    while any(map(_alive, pids)) and time.monotonic() < end:
        time.sleep(0.1)
    running = [pid for pid in pids if _alive(pid)]
    for pid in running:
        os.kill(pid, signal.SIGKILL)
    return running


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads process states from /proc")
def test_workers_end_when_their_parent_is_killed(tmp_path):
    # Within a few polls of the parent going (the deadline is generous: a loaded machine).
    assert _workers_after_parent_killed(tmp_path, "watched", wait=30) == []


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads process states from /proc")
def test_control_joblib_workers_outlive_a_killed_parent(tmp_path):
    # Without the watcher the workers sleep on: the test above can fail.
    assert len(_workers_after_parent_killed(tmp_path, "plain", wait=3)) == 2


def test_one_thread_below_the_threshold_all_cores_above():
    small, large = sphstudy.Case(n=161), sphstudy.Case(n=1281)
    assert step_seconds(small) < THREADED_STEP_SECONDS <= step_seconds(large)
    assert threads_for(small, 2) == 1 and threads_for(small, 1) == 1
    assert threads_for(large, 2) == 2 and threads_for(large, 1) == 1


def test_a_step_costs_in_proportion_to_the_particles_and_the_stages():
    # Four times the particles (n - 1 doubled), four times the step; RK4 evaluates four times Euler's.
    one = step_seconds(sphstudy.Case(n=201))
    assert step_seconds(sphstudy.Case(n=401)) / one == pytest.approx(4, rel=0.02)
    assert step_seconds(sphstudy.Case(n=201, integrator="rk4")) / one == pytest.approx(4, rel=1e-12)


@pytest.mark.parametrize("given, recorded", [([], 1), (["--threads", "2"], 2)])
def test_a_case_file_records_its_numba_threads(tmp_path, given, recorded):
    import numba
    import xarray as xr

    out = tmp_path / "case.nc"
    subprocess.run([sys.executable, "-m", "sphstudy", "run", "--n", "11", "--t-end", "0.2", "-q",
                    "-o", str(out), *given], check=True)
    with xr.open_dataset(out) as data:
        assert data.attrs["numba_threads"] == min(recorded, numba.config.NUMBA_NUM_THREADS)
