"""Snakemake on the repository's Snakefile, for the workflow tests: a finished run, and a run
stopped by a signal once something has appeared (a kill, Ctrl-C)."""
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile")]
# Snakemake and its jobs import this checkout's package, whatever the folder they run in.
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join(
    [str(ROOT / "src"), *filter(None, [os.environ.get("PYTHONPATH")])])}


def snakemake(workdir, *args, check=True, **kwargs):
    """Run snakemake on the repository's Snakefile in ``workdir``; the finished process."""
    kwargs.setdefault("env", ENV)
    result = subprocess.run([*SNAKEMAKE, *args], cwd=workdir, capture_output=True, text=True, **kwargs)
    if check and result.returncode != 0:
        raise AssertionError(result.stdout[-3000:] + result.stderr[-3000:])
    return result


def wait_for(predicate, seconds):
    """Whether ``predicate()`` came true within ``seconds`` (polled every 50 ms)."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.05)
    return False


def stopped_snakemake(workdir, args, started, stop, seconds):
    """Snakemake with ``args`` in ``workdir``, in its own session, sent signal ``stop`` on its process
    group (as a terminal would: Snakemake and its running jobs) once ``started()`` is true, which it
    must become within ``seconds``; the finished process."""
    process = subprocess.Popen([*SNAKEMAKE, *args], cwd=workdir, stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL, start_new_session=True, env=ENV)
    try:
        assert wait_for(started, seconds)
    finally:
        os.killpg(process.pid, stop)
        process.wait(timeout=120)
    return process
