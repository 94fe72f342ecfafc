"""A Snakemake job that computes in its own process (``sphstudy reference``, ``sphstudy batch
--jobs 1``) ends when the process that started it is killed (``workers.end_with_starter``), also
through the ``bash -c`` that Snakemake runs every job in; without the watcher it computes on."""
import os
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sphstudy.common import workers

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(),
                                reason="reads process states from /proc")

# A stand-in for Snakemake: starts the command it is given and sleeps far longer than the test.
_STARTER = "import subprocess, sys, time; subprocess.Popen(sys.argv[1:]); time.sleep(600)"
# Minutes of work each (the cost model's estimates: about 100 s and 70 s on one core).
REFERENCE = "cellular_n1024_spectral"
CASE = "plate_n81_h1.28_ghost1_t_end2000"


def _stat(pid):
    """The fields of /proc/``pid``/stat after the command name (state first), or None."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None


def _alive(pid):
    """Whether process ``pid`` runs (a zombie waiting for its reaper does not)."""
    fields = _stat(pid)
    return fields is not None and fields[0] != "Z"


def _children(pid):
    return [int(entry.name) for entry in Path("/proc").iterdir()
            if entry.name.isdigit() and (_stat(entry.name) or [0, 0])[1] == str(pid)]


def _job_below(starter, deadline):
    """The job: the Python process the starter started, directly or through a shell (not a fork of
    the starter that has yet to become the command)."""
    while time.monotonic() < deadline:
        for pid in [*(below := _children(starter)), *(pid for child in below for pid in _children(child))]:
            try:
                argv = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
            except OSError:
                continue
            if argv[0] == sys.executable.encode() and _STARTER.encode() not in argv:
                return pid
        time.sleep(0.05)
    raise AssertionError("the job did not start")


def _threads(pid):
    try:
        return len(os.listdir(f"/proc/{pid}/task"))
    except OSError:
        return 0


def _cpu_seconds(pid):
    fields = _stat(pid)
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK") if fields else 0.0


def _job_after_starter_killed(command, ready, wait):
    """Start ``command`` under the stand-in starter, SIGKILL the starter once ``ready(job pid)``,
    wait up to ``wait`` s for the job to end; whether it still runs (it is killed before returning)."""
    starter = subprocess.Popen([sys.executable, "-c", _STARTER, *command])
    job = None
    try:
        deadline = time.monotonic() + 120
        job = _job_below(starter.pid, deadline)
        while not ready(job) and time.monotonic() < deadline:
            assert _alive(job), "the job ended before its starter was killed"
            time.sleep(0.05)
        assert ready(job) and _alive(job), "the job did not get going"
        starter.kill()
        starter.wait()
        end = time.monotonic() + wait
        while _alive(job) and time.monotonic() < end:
            time.sleep(0.1)
        return _alive(job)
    finally:
        starter.kill()
        starter.wait()
        if job is not None and _alive(job):
            os.kill(job, signal.SIGKILL)


def _watching(job):
    # Nothing before the command's first line starts a thread (the imports and argparse start none),
    # so a second thread means the watcher has started.
    return _threads(job) >= 2


def _as_snakemake_runs_it(command, log):
    """``command`` in the shell Snakemake runs a job's ``shell:`` in."""
    return ["/bin/bash", "-c", f"set -euo pipefail; {shlex.join(command)} > {shlex.quote(str(log))} 2>&1"]


@pytest.mark.slow
def test_a_reference_ends_when_its_starter_is_killed(tmp_path):
    command = [sys.executable, "-m", "sphstudy", "reference", REFERENCE, "-o", str(tmp_path / "r.nc")]
    assert not _job_after_starter_killed(command, _watching, wait=30)
    assert not (tmp_path / "r.nc").exists()


@pytest.mark.slow
def test_a_batch_of_one_process_ends_when_snakemake_is_killed_above_its_shell(tmp_path):
    # The shell stays alive waiting for the job: only the shell's parent changing shows the starter gone.
    command = [sys.executable, "-m", "sphstudy", "batch", "--jobs", "1", str(tmp_path / f"{CASE}.nc")]
    assert not _job_after_starter_killed(_as_snakemake_runs_it(command, tmp_path / "log"), _watching,
                                         wait=30)
    assert not (tmp_path / f"{CASE}.nc").exists()


@pytest.mark.slow
def test_control_the_same_batch_without_the_watcher_computes_on(tmp_path):
    # The batch's work through the API (no command, no watcher): the tests above can fail.
    code = f"from sphstudy.running.batch import run; run([{str(tmp_path / f'{CASE}.nc')!r}])"
    command = _as_snakemake_runs_it([sys.executable, "-c", code], tmp_path / "log")
    assert _job_after_starter_killed(command, lambda job: _cpu_seconds(job) > 3, wait=3)


def test_the_starter_is_the_parent_unless_the_parent_only_runs_a_command_string():
    script = "import os; from sphstudy.common import workers; workers.end_with_starter(); print(os.getpid(), workers._watched[0])"
    pid, links = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                                check=True).stdout.split(" ", 1)
    assert eval(links) == [(int(pid), os.getpid())]
    pid, links = subprocess.run(["/bin/bash", "-c", f"set -e; {shlex.join([sys.executable, '-c', script])}; true"],
                                capture_output=True, text=True, check=True).stdout.split(" ", 1)
    (job, shell), (shell_again, starter) = eval(links)
    assert job == int(pid) and shell == shell_again != os.getpid() and starter == os.getpid()


def test_an_interactive_shell_is_a_starter():
    # A shell without -c (a terminal's) is the process a command typed there is started by.
    shell = subprocess.Popen(["/bin/bash", "-i"], stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
    try:
        assert not workers._runs_a_command_string(shell.pid)
    finally:
        shell.kill()
        shell.wait()


# Sends this process SIGINT when the command starts importing its CLI (as Ctrl-C in that second).
_CTRL_C_WHILE_IMPORTING = """
import os, signal, sys

class CtrlC:
    def find_spec(self, name, path, target=None):
        if name == "sphstudy.cli":
            os.kill(os.getpid(), signal.SIGINT)

sys.meta_path.insert(0, CtrlC())
"""


@pytest.mark.parametrize("command", [[str(Path(sys.executable).with_name("sphstudy"))],
                                     [sys.executable, "-m", "sphstudy"]], ids=["entry point", "-m"])
def test_ctrl_c_while_the_command_imports_is_one_line(tmp_path, command):
    # The installed entry point (pip install -e .) and python -m: the CLI is imported inside the handler.
    if not Path(command[0]).is_file():
        pytest.skip("the package's entry point is not installed next to this interpreter")
    (tmp_path / "sitecustomize.py").write_text(_CTRL_C_WHILE_IMPORTING)
    environment = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(tmp_path),
                                                                            os.environ.get("PYTHONPATH")]))}
    result = subprocess.run([*command, "run", "--n", "11", "-o", str(tmp_path / "x.nc")],
                            capture_output=True, text=True, env=environment)
    assert (result.returncode, result.stderr) == (130, "sphstudy: interrupted while starting; nothing written\n")
    assert not (tmp_path / "x.nc").exists()
