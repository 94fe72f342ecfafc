"""Faults and integrity: non-finite results, interrupted and killed runs and writes, a full disk,
file modes under the umask, checksums of the fields, ``sphstudy info`` and ``sphstudy clean``."""
import io as text_io
import os
import pty
import re
import select
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import netCDF4
import numpy as np
import pytest

from sphstudy import Case, CaseError, read_case, solve, write_case
from sphstudy.stepping import integrators, loops
from sphstudy.cli import CANNOT_WRITE
from sphstudy.stepping.integrators import integrate
from sphstudy.files.netcdf import CHECKSUM, TEMP_MARK, CorruptFile, fields_digest, leftovers, verify
from sphstudy.common.progress import Progress
from sphstudy.common.provenance import git_commit
from sphstudy.running.fixed_problem import build
from sphstudy.running.solver import RunFailure
from sphstudy.study.table import read_runs

SPHSTUDY = [sys.executable, "-m", "sphstudy"]
HOST = socket.gethostname()  # in temporary files' names (a name of letters, digits, dots, dashes)


def one_line(stderr):
    return len(stderr.strip().splitlines()) == 1 and "Traceback" not in stderr


# --- results that are not finite ------------------------------------------------------------------

def test_the_widest_temperatures_allowed_run_to_finite_errors():
    """|Ti - Tb| = 2e100 (the input bound): the band tolerance stays finite and the run completes
    with the errors of the plate at Ti = 100, scaled (they are in percent of Ti)."""
    wide = solve(Case(n=11, t_end=0.01, Ti=1e100, Tb=-1e100))
    usual = solve(Case(n=11, t_end=0.01, Ti=100.0, Tb=-100.0))
    assert wide.attrs["status"] == "completed"
    np.testing.assert_allclose(wide.data_vars["max_abs_error"][1], usual.data_vars["max_abs_error"][1],
                               rtol=1e-9)


def test_non_finite_errors_are_no_result():
    """Finite fields, but errors in percent of a subnormal Ti overflow. Such a Ti is no longer a
    case (|Ti| >= 1e-100); the solver's own check stays, tested on a case forced past Case's."""
    with pytest.raises(CaseError, match="1e-100"):
        Case(n=11, t_end=0.01, Ti=5e-324, Tb=100.0)
    forced = Case(n=11, t_end=0.01, Ti=1.0, Tb=100.0)
    object.__setattr__(forced, "Ti", 5e-324)
    with pytest.raises(RunFailure) as caught:
        solve(forced)
    assert caught.value.record.attrs["status"] == "unstable"
    assert "error" in str(caught.value) and "not finite" in str(caught.value)


def test_overflowing_temperatures_are_refused_before_running(tmp_path):
    out = tmp_path / "x.nc"
    result = subprocess.run([*SPHSTUDY, "run", "--Ti=1e308", "--Tb=-1e308", "--n", "11", "--t-end",
                             "0.01", "-o", str(out)], capture_output=True, text=True)
    assert result.returncode == 2 and one_line(result.stderr) and "--Ti = 1e+308" in result.stderr
    assert not out.exists()


# --- chunked stepping -----------------------------------------------------------------------------

@pytest.mark.parametrize("name", [name for name, record in integrators.INTEGRATORS.items()
                                  if not record.implicit])
@pytest.mark.parametrize("dt", [0.01, 0.9])  # stable; unstable (Euler's limit 0.57 s, RK4's 0.79 s): stopped
def test_chunks_give_the_single_loop_bit_for_bit(name, dt, monkeypatch):
    op = build(Case(n=11))[2]
    u0 = np.full(op.A.shape[0], 100.0)
    out_steps = [5, 13, 100]  # an output inside a chunk, one at a chunk's end (14 = 2 x 7), the end

    def run(steps_per_chunk):
        products = integrators.INTEGRATORS[name].rhs_per_step
        monkeypatch.setattr(loops, "CHUNK_WORK", steps_per_chunk * u0.size * products)
        seen = []
        result = integrate(name, op, u0, dt, out_steps, (0.0, 100.0), 1e-7, seen.append)
        return result, seen

    whole, whole_seen = run(10**6)
    chunked, chunked_seen = run(7)
    np.testing.assert_array_equal(chunked.states, whole.states)
    assert (chunked.failed_step, chunked.overshoot) == (whole.failed_step, whole.overshoot)
    if dt == 0.01:
        assert whole.failed_step == 0 and len(whole.states) == 3 and whole_seen == [100]
        assert chunked_seen == [*range(7, 100, 7), 100]
    else:
        assert whole.failed_step > 0 and chunked_seen == list(range(7, whole.failed_step, 7))


# --- progress -------------------------------------------------------------------------------------

def test_progress_line_for_long_runs_only(monkeypatch):
    clock = iter([0.0, 1.0, 1.1, 2.0])
    monkeypatch.setattr("sphstudy.common.progress.time.monotonic", lambda: next(clock))
    stream = text_io.StringIO()
    progress = Progress(stream)
    progress.start(0.001, 8000)  # at 0 s
    progress(1000)  # at 1 s: 1000 steps/s, 7 s to go
    assert stream.getvalue() == "\rt = 1 / 8 s, 1,000 steps/s, ETA 0:00:07"
    progress(1100)  # 0.1 s later: not redrawn yet
    assert progress.t == pytest.approx(1.1) and stream.getvalue().count("\r") == 1
    progress.finish()
    assert stream.getvalue().endswith("\r" + " " * 39 + "\r")

    clock = iter([0.0, 1.0])
    short = Progress(stream := text_io.StringIO())
    short.start(0.001, 2000)
    short(1000)  # 2 s in all: no line
    short.finish()
    assert stream.getvalue() == ""


# --- interrupted runs -----------------------------------------------------------------------------

def read_terminal(master, until=None, timeout=60.0):
    """Text from a pseudo-terminal's master side: until ``until`` appears, or until the other side
    is closed."""
    text, deadline = "", time.monotonic() + timeout
    while (until is None or until not in text) and time.monotonic() < deadline:
        if select.select([master], [], [], 0.1)[0]:
            try:
                chunk = os.read(master, 4096)
            except OSError:  # EIO: every process holding the terminal has ended
                break
            if not chunk:
                break
            text += chunk.decode()
    return text


@pytest.mark.parametrize("signum, words", [(signal.SIGINT, "interrupted at t = "),
                                           (signal.SIGTERM, "terminated by SIGTERM at t = ")])
@pytest.mark.slow
def test_signal_during_stepping_stops_within_a_second(tmp_path, signum, words):
    """A run of 8e6 Euler steps (minutes) on a terminal shows its progress line; a signal sent once
    it is stepping ends it promptly with 128 + signal, one line, no traceback, no file."""
    out = tmp_path / "long.nc"
    master, terminal = pty.openpty()
    run = subprocess.Popen([*SPHSTUDY, "run", "--dt", "1e-6", "-o", str(out)],
                           stdout=subprocess.DEVNULL, stderr=terminal)
    os.close(terminal)
    try:
        shown = read_terminal(master, until="ETA")
        assert re.search(r"t = [0-9.]+ / 8 s, [0-9,]+ steps/s, ETA 0:[0-9]{2}:[0-9]{2}", shown), shown
        run.send_signal(signum)
        sent = time.monotonic()
        run.wait(timeout=30)
        assert time.monotonic() - sent < 2.0
        text = (shown + read_terminal(master)).replace("\r\n", "\n")
    finally:
        run.kill()
        os.close(master)
    assert run.returncode == 128 + signum and "Traceback" not in text
    message = text.split("\r")[-1]  # after the progress line, erased
    assert one_line(message) and words in message and "nothing written" in message, text
    assert 0 < float(message.split("t = ")[1].split()[0]) < 8
    assert list(tmp_path.iterdir()) == []


def test_no_progress_line_in_logs_or_when_quiet(monkeypatch):
    class Terminal(text_io.StringIO):
        def isatty(self):
            return True

    monkeypatch.setattr(sys, "stderr", text_io.StringIO())  # a log
    assert Progress.for_terminal(quiet=False).stream is None
    monkeypatch.setattr(sys, "stderr", Terminal())
    assert Progress.for_terminal(quiet=True).stream is None
    assert Progress.for_terminal(quiet=False).stream is sys.stderr


# --- killed writes --------------------------------------------------------------------------------

WRITER = """
import sys
import numpy as np
from sphstudy.common.signals import Terminated, catch_termination
from sphstudy.files.netcdf import CaseData, write_case
catch_termination()
values = np.arange(4_000_000, dtype=float)  # 32 MB, written as 8 variables
data = CaseData({f"v{i}": ("i", values, {}) for i in range(8)}, {"i": ("i", values, {})}, {})
print("writing", flush=True)
try:
    write_case(data, sys.argv[1])
except Terminated as stop:
    sys.exit(128 + stop.signum)
"""


def kill_during_write(target, signum):
    """Run WRITER and send ``signum`` once its temporary file exists; retried until the signal
    lands during the write (not before it starts or after the rename)."""
    for _ in range(5):
        writer = subprocess.Popen([sys.executable, "-c", WRITER, str(target)], stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, text=True)
        assert writer.stdout.readline() == "writing\n"
        while writer.poll() is None and not list(target.parent.glob(f"*{TEMP_MARK}*")):
            time.sleep(0.005)
        writer.send_signal(signum)
        writer.communicate(timeout=30)
        if not target.exists():
            return writer
        target.unlink()
    pytest.fail("the signal never landed during the write")


def test_sigterm_during_write_leaves_nothing(tmp_path):
    target = tmp_path / "big.nc"
    writer = kill_during_write(target, signal.SIGTERM)
    assert writer.returncode == 128 + signal.SIGTERM
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_sigkill_leftover_is_found_and_cleaned(tmp_path):
    target = tmp_path / "sub" / "big.nc"
    target.parent.mkdir()
    writer = kill_during_write(target, signal.SIGKILL)
    assert writer.returncode == -signal.SIGKILL
    (leftover,) = target.parent.iterdir()
    assert leftover.name.startswith(f"big.nc{TEMP_MARK}{HOST}-{writer.pid}-")
    alive = tmp_path / f"other.nc{TEMP_MARK}{HOST}-{os.getpid()}-0123abcd"  # a live writer's: kept
    remote = tmp_path / f"far.nc{TEMP_MARK}elsewhere-{writer.pid}-0123abcd"  # not checkable: kept
    unrelated = tmp_path / f"notes{TEMP_MARK}draft.txt"  # not the pattern: kept
    for kept in (alive, remote, unrelated):
        kept.write_bytes(b"")
    assert leftovers(tmp_path) == [leftover]
    listed = subprocess.run([*SPHSTUDY, "clean", str(tmp_path), "--dry-run"], capture_output=True,
                            text=True, check=True)
    assert str(leftover) in listed.stdout and leftover.exists()
    cleaned = subprocess.run([*SPHSTUDY, "clean", str(tmp_path)], capture_output=True, text=True,
                             check=True)
    assert f"removed {leftover}" in cleaned.stdout and "1 leftover" in cleaned.stdout
    assert sorted(tmp_path.rglob("*")) == sorted([target.parent, alive, remote, unrelated])


def test_next_write_removes_dead_leftovers_of_its_target(tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)
    stale = tmp_path / f"c.nc{TEMP_MARK}{HOST}-{dead.stdout.strip()}-0123abcd"
    other = tmp_path / f"d.nc{TEMP_MARK}{HOST}-{dead.stdout.strip()}-0123abcd"  # another target's
    stale.write_bytes(b"partial")
    other.write_bytes(b"partial")
    write_case(solve(Case(n=11, t_end=1.0)), tmp_path / "c.nc")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.nc", other.name]


@pytest.mark.slow
def test_disk_full_is_one_line_and_leaves_nothing(tmp_path):
    disk = tmp_path / "small"
    disk.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=200k", "tmpfs", str(disk)],
                      capture_output=True).returncode:
        pytest.skip("cannot mount a tmpfs (needs root)")
    try:
        out = disk / "x.nc"  # 5 output times of 3 fields of 81 x 81: 0.8 MB
        result = subprocess.run([*SPHSTUDY, "run", "--n", "81", "--t-end", "0.05", "--times", "0.01",
                                 "0.02", "0.03", "0.04", "-o", str(out)], capture_output=True, text=True)
        assert result.returncode == CANNOT_WRITE and one_line(result.stderr), result.stderr
        assert f"cannot write {out}" in result.stderr
        assert list(disk.iterdir()) == []
    finally:
        subprocess.run(["umount", str(disk)], check=True)


# --- numba's cache --------------------------------------------------------------------------------

def _run_with_cache(cache, out, prelude=""):
    """``sphstudy run`` of a small case with numba's cache in ``cache``, after ``prelude`` (code)."""
    script = f"{prelude}\nimport sys\nfrom sphstudy.cli import main\nsys.exit(main(sys.argv[1:]))"
    return subprocess.run([sys.executable, "-c", script, "run", "--n", "5", "--t-end", "0.2", "-q",
                           "-o", str(out)], capture_output=True, text=True,
                          env={**os.environ, "NUMBA_CACHE_DIR": str(cache)})


@pytest.mark.slow
def test_a_damaged_numba_cache_is_compiled_afresh_and_said(tmp_path):
    cache = tmp_path / "cache"
    assert _run_with_cache(cache, tmp_path / "first.nc").returncode == 0
    files = sorted(cache.rglob("*.nb[ic]"))
    assert files
    for k, path in enumerate(files):  # garbage, empty and truncated files
        content = path.read_bytes()
        path.write_bytes([b"garbage\n", b"", content[: len(content) // 2]][k % 3])
    again = _run_with_cache(cache, tmp_path / "again.nc")
    assert again.returncode == 0 and one_line(again.stderr), again.stderr
    assert "could not be read" in again.stderr and "compiling afresh" in again.stderr
    with netCDF4.Dataset(tmp_path / "first.nc") as first, netCDF4.Dataset(tmp_path / "again.nc") as second:
        assert fields_digest(first) == fields_digest(second)
    third = _run_with_cache(cache, tmp_path / "third.nc")  # the cache was written afresh
    assert third.returncode == 0 and third.stderr == ""


def test_a_numba_cache_that_cannot_be_written_is_one_line(tmp_path):
    full = ("import errno\nfrom numba.core import caching\n"
            "def full(self, *args): raise OSError(errno.ENOSPC, 'No space left on device')\n"
            "caching.IndexDataCacheFile._save_index = full")
    result = _run_with_cache(tmp_path / "cache", tmp_path / "case.nc", prelude=full)
    assert result.returncode == CANNOT_WRITE and one_line(result.stderr), result.stderr
    assert "numba's cache" in result.stderr and "No space left" in result.stderr
    assert "NUMBA_CACHE_DIR" in result.stderr and not (tmp_path / "case.nc").exists()


# --- file modes -----------------------------------------------------------------------------------

@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o077, 0o600)])
@pytest.mark.slow
def test_written_file_mode_follows_the_umask(tmp_path, umask, mode):
    out = tmp_path / "c.nc"
    subprocess.run([*SPHSTUDY, "run", "--n", "11", "--t-end", "1", "-q", "-o", str(out)], check=True,
                   umask=umask)
    assert out.stat().st_mode & 0o777 == mode


# --- checksums and provenance ---------------------------------------------------------------------

@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """A case file and the computed temperatures written in it."""
    path = tmp_path_factory.mktemp("case") / "c.nc"
    data = solve(Case(n=21, t_end=4.0))
    write_case(data, path)
    return path, data.data_vars["T"][1]


def test_a_flipped_byte_in_a_temperature_is_caught(written, tmp_path):
    path, T = written
    verify(path)
    raw = path.read_bytes()
    value = T[0, 10, 10].tobytes()  # the centre (no mirror image); little endian as stored here
    assert raw.count(value) == 1
    at = raw.index(value) + 3
    damaged = tmp_path / "damaged.nc"
    damaged.write_bytes(raw[:at] + bytes([raw[at] ^ 0x10]) + raw[at + 1:])
    with pytest.raises(CorruptFile) as caught:
        read_case(damaged)
    message = str(caught.value)
    assert str(damaged) in message and "\n" not in message and CHECKSUM in message
    with pytest.raises(CorruptFile):
        read_runs([damaged])


def test_a_value_rewritten_in_place_is_caught(written, tmp_path):
    path, _ = written
    changed = tmp_path / "changed.nc"
    changed.write_bytes(path.read_bytes())
    with netCDF4.Dataset(changed, "a") as nc:
        nc.variables["time"][0] = 2.0
    with pytest.raises(CorruptFile):
        verify(changed)
    foreign = tmp_path / "foreign.nc"
    foreign.write_text("not netCDF")
    with pytest.raises(CorruptFile, match="not a readable netCDF"):
        verify(foreign)


@pytest.mark.slow
def test_rerun_gives_the_same_checksum_and_records_its_commit(written, tmp_path):
    path, _ = written
    again = write_case(solve(Case(n=21, t_end=4.0)), tmp_path / "again.nc")
    first, second = read_case(path).attrs, read_case(again).attrs
    assert first["solve_seconds"] != second["solve_seconds"]  # timings differ, fields do not
    with netCDF4.Dataset(path) as one, netCDF4.Dataset(again) as other:
        assert fields_digest(one) == fields_digest(other)
    assert first[CHECKSUM] != second[CHECKSUM] and len(first[CHECKSUM]) == 64  # timings are sealed
    assert first["sphstudy_commit"] == git_commit()


def test_git_commit_of_the_source_tree(tmp_path):
    package = Path(integrators.__file__).parent
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=package, capture_output=True, text=True)
    if head.returncode:
        pytest.skip("sphstudy is not imported from a git checkout")
    assert git_commit().split("+")[0] == head.stdout.strip()
    assert git_commit().removeprefix(head.stdout.strip()) in ("", "+dirty")
    assert git_commit(tmp_path) == "unknown"


@pytest.mark.slow
def test_case_seconds_spans_the_solve():
    start = time.perf_counter()
    attrs = solve(Case(n=21, t_end=1.0)).attrs
    wall = time.perf_counter() - start
    assert attrs["build_seconds"] + attrs["solve_seconds"] < attrs["case_seconds"] <= wall


# --- sphstudy info --------------------------------------------------------------------------------

def test_info_describes_a_file(written):
    path, _ = written
    result = subprocess.run([*SPHSTUDY, "info", str(path)], capture_output=True, text=True, check=True)
    lines = result.stdout.splitlines()
    ds = read_case(path)
    assert "status: completed" in lines and "  * n = 21" in lines and "  * t_end = 4" in lines
    assert "    h_over_dx = 1.28" in lines  # a default: not marked
    for k, t in enumerate(ds.time.values):
        assert (f"  t = {t:g} s: centre {float(ds.centre_error[k]):+.4f}, max |error| "
                f"{float(ds.max_abs_error[k]):.4f}, RMS {float(ds.rms_error[k]):.4f}") in lines
    for key in ("dt_limit", "case_seconds", "numba_version", "sphstudy_commit", "host_machine"):
        assert any(line.startswith(f"    {key} = ") for line in lines), key
    assert lines[-1].startswith("checksum: OK")


@pytest.mark.slow
def test_info_errors_are_one_line_exit_2(written, tmp_path):
    path, _ = written
    damaged = tmp_path / "damaged.nc"
    damaged.write_bytes(path.read_bytes())
    with netCDF4.Dataset(damaged, "a") as nc:
        nc.variables["T"][0, 0, 0] = 1.0
    text = tmp_path / "notes.nc"
    text.write_text("not netCDF")
    table = tmp_path / "table.nc"
    with netCDF4.Dataset(table, "w") as nc:
        nc.createDimension("x", 1)
    for bad, words in ((damaged, "not match"), (tmp_path / "missing.nc", "no such file"),
                       (text, "not a netCDF file"), (table, "not a sphstudy case file")):
        result = subprocess.run([*SPHSTUDY, "info", str(bad)], capture_output=True, text=True)
        assert result.returncode == 2 and one_line(result.stderr), result.stderr
        assert str(bad) in result.stderr and words in result.stderr
    assert result.stdout == "" and "checksum: FAILED" in subprocess.run(
        [*SPHSTUDY, "info", str(damaged)], capture_output=True, text=True).stdout
