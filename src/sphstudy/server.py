"""The warm server: one process imports numpy, scipy, netCDF4, numba and sphstudy and starts numba's
compiler once; every ``python -m sphstudy run`` of a study job is then run by a worker forked from
it, which skips the ~1 s of start-up a fresh process pays (README, "Per-job overhead").

The Snakefile starts the server before the first job (``start``) and stops it after the last
(``stop``); a job finds it through $SPHSTUDY_SERVER. A worker runs what the job would run: the same
arguments, in the job's folder, with its environment, umask and standard streams (passed over the
socket), and the job exits with the worker's status. A job hands its run over only if the server
runs the same code under the same import-time environment (``fingerprint``); otherwise, or when no
server answers, it runs the case itself, as it would without one. A worker whose job is killed is
stopped as the job would be (no output written). Linux: Unix sockets that pass file descriptors,
and poll's RDHUP.

This module imports only the standard library: it is what a job imports before it knows whether it
needs numpy at all.
"""
import argparse
import atexit
import hashlib
import json
import os
import select
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import traceback
from pathlib import Path

ENV = "SPHSTUDY_SERVER"  # the socket of the server a job hands its run to
NO_SERVER_ENV = "SPHSTUDY_NO_SERVER"  # set (to anything) to run every job in its own process
SERVED = ("run",)  # the subcommands handed over: the one a study runs once per case

# Environment read when numpy, numba, BLAS or Python start: a worker inherits the server's values, so
# a job whose values differ runs itself. What Snakemake sets for a job of n threads is in
# JOB_THREAD_VARIABLES; the server is started with those of a one-thread job (the case rule's).
_IMPORT_TIME_ENV = ("NUMBA_", "OMP_", "OPENBLAS_", "GOTO_", "MKL_", "VECLIB_", "NUMEXPR_",
                    "PYTHON", "LD_")
JOB_THREAD_VARIABLES = ("OMP_NUM_THREADS", "GOTO_NUM_THREADS", "OPENBLAS_NUM_THREADS",
                        "MKL_NUM_THREADS", "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS")

_ANSWER_SECONDS = 60.0  # how long a job waits for the server to take its run (it starts in ~1 s)
_GRACE_SECONDS = 1.0  # how long a worker whose job has gone may take to stop by itself
_HANGUP = getattr(select, "POLLRDHUP", 0) | select.POLLHUP  # the job closed its end (RDHUP: Linux)
_PACKAGE = Path(__file__).parent


def thread_variables(threads):
    """The thread variables (``JOB_THREAD_VARIABLES``) as Snakemake sets them for a job of
    ``threads`` threads."""
    return {name: str(threads) for name in JOB_THREAD_VARIABLES}


def fingerprint(environ, package=_PACKAGE):
    """Hash of what a run's behaviour depends on besides its arguments: this interpreter, the
    package's source files and the import-time environment variables (``_IMPORT_TIME_ENV``)."""
    digest = hashlib.sha256(f"{sys.executable}\0{sys.version}\0".encode())
    for path in sorted(package.glob("*.py")):
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    for key in sorted(environ):
        if key.startswith(_IMPORT_TIME_ENV):
            digest.update(f"{key}={environ[key]}\0".encode())
    return digest.hexdigest()


# --- the job's side --------------------------------------------------------------------------------

def forward(argv, environ=os.environ):
    """Hand ``sphstudy argv`` to the server named by $SPHSTUDY_SERVER and wait for it: its exit
    status, or None if no server takes the run (the caller then runs it itself)."""
    path = environ.get(ENV)
    if not path or not argv or argv[0] not in SERVED:
        return None
    connection = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    with connection:
        try:
            connection.connect(path)
            request = {"argv": list(argv), "cwd": os.getcwd(), "env": dict(environ),
                       "umask": _umask(), "fingerprint": fingerprint(environ)}
            socket.send_fds(connection, [b"R"], [0, 1, 2])
            connection.sendall(json.dumps(request).encode() + b"\n")
            connection.settimeout(_ANSWER_SECONDS)
            answers = connection.makefile("rb")
            answer = json.loads(answers.readline())
        except (OSError, ValueError):  # no server, gone, or silent: run here
            return None
        if not answer["accepted"]:
            print(f"sphstudy: the warm server did not take this run ({answer['why']}); running it "
                  "here", file=sys.stderr)
            return None
        connection.settimeout(None)
        try:
            return json.loads(answers.readline())["status"]
        except (OSError, ValueError):
            print(f"sphstudy: the warm server's worker (pid {answer['pid']}) ended without an exit "
                  "status", file=sys.stderr)
            return 1


def _umask():
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


# --- the server's side -----------------------------------------------------------------------------

def serve(path, parent=None):
    """Listen on the Unix socket ``path`` and fork a worker for each job until SIGTERM, or until
    ``parent`` (a pid) is no longer this process's parent. The socket is bound before the imports,
    so a job that connects meanwhile waits in the queue instead of starting alone."""
    listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    listener.bind(path)
    listener.listen(64)
    server = os.getpid()
    signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(0))
    try:
        _log(f"server pid {server} on {path}: starting")
        start = time.perf_counter()
        own = fingerprint(os.environ)
        _warm()
        _log(f"ready after {time.perf_counter() - start:.2f} s")
        workers = _Workers(listener)
        while parent is None or os.getppid() == parent:
            if workers.wait():
                connection, _ = listener.accept()
                sys.stdout.flush()
                sys.stderr.flush()
                pid = os.fork()
                if pid == 0:
                    status = 130
                    try:
                        workers.close_all()
                        status = _work(connection, own)
                    finally:
                        os._exit(status)
                workers.add(pid, connection)
        _log(f"parent {parent} has ended: stopping")
    finally:
        if os.getpid() == server:
            listener.close()
            os.unlink(path)


class _Workers:
    """The server's running workers, each with its job's connection. A job that closes it before
    its worker has ended was killed: the worker is interrupted (SIGINT: Python code, such as the file
    write, stops at once and removes its temporary file) and, if it is still running after
    _GRACE_SECONDS (numba's loops do not return to Python until they finish), killed."""

    def __init__(self, listener):
        self.listener = listener
        self.poller = select.poll()
        self.poller.register(listener, select.POLLIN)
        self.running = {}  # pid: [connection, start time, deadline to be killed by or None]
        self.by_fd = {}  # connection fd: pid

    def add(self, pid, connection):
        self.running[pid] = [connection, time.perf_counter(), None]
        self.by_fd[connection.fileno()] = pid
        self.poller.register(connection, _HANGUP)

    def wait(self):
        """Wait up to 0.2 s, handling ended jobs and workers; whether a job is waiting."""
        waiting = False
        for fd, _ in self.poller.poll(200):
            if fd == self.listener.fileno():
                waiting = True
            else:
                pid = self._forget(fd)
                if self.running[pid][2] is None:
                    os.kill(pid, signal.SIGINT)  # ignored by a worker that has sent its status
                    self.running[pid][2] = time.perf_counter() + _GRACE_SECONDS
        for pid, (_, _, deadline) in self.running.items():
            if deadline is not None and time.perf_counter() > deadline:
                os.kill(pid, signal.SIGKILL)
        self._reap()
        return waiting

    def close_all(self):
        """In a new worker: close the listener and the other workers' connections, so that a job
        sees its own worker's end."""
        self.listener.close()
        for connection, _, _ in self.running.values():
            connection.close()

    def _forget(self, fd):
        self.poller.unregister(fd)
        pid = self.by_fd.pop(fd)
        self.running[pid][0].close()
        return pid

    def _reap(self):
        while self.running:
            pid, status = os.waitpid(-1, os.WNOHANG)
            if pid == 0:
                return
            connection, started, _ = self.running[pid]
            if connection.fileno() >= 0:
                self._forget(connection.fileno())
            del self.running[pid]
            _log(f"pid {pid} ended with status {os.waitstatus_to_exitcode(status)} after "
                 f"{time.perf_counter() - started:.2f} s")


def _warm():
    """Import everything a run imports and start numba's compiler (its first compilation sets up
    the type registries), but not numba's threading layer: GNU OpenMP breaks in a process forked
    after its parent started it, and a worker run with --threads starts its own."""
    import netCDF4  # noqa: F401
    import numba
    import scipy.sparse.linalg  # noqa: F401

    from . import cli, io, solver  # noqa: F401

    numba.njit(lambda x: x + 1)(1)


def _work(connection, own):
    """A forked worker: take one job's request off ``connection``, run it as the job would and send
    back the exit status; the exit status."""
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    _, streams, _, _ = socket.recv_fds(connection, 1, 3)
    request = json.loads(connection.makefile("rb").readline())
    command = " ".join(["sphstudy", *request["argv"]])
    if request["fingerprint"] != own:
        _log(f"pid {os.getpid()} refused: {command} (other code or import-time environment)")
        _send(connection, accepted=False, why="it runs other code or another import-time "
                                              "environment, e.g. NUMBA_* or *_NUM_THREADS")
        return 0
    _log(f"pid {os.getpid()} serves: {command}")
    _send(connection, accepted=True, pid=os.getpid())
    for target, stream in enumerate(streams):
        os.dup2(stream, target)
        os.close(stream)
    os.chdir(request["cwd"])
    os.umask(request["umask"])
    os.environ.clear()
    os.environ.update(request["env"])
    status = _run(request["argv"])
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the job ends once it has the status: no interrupt
    sys.stdout.flush()
    sys.stderr.flush()
    _send(connection, status=status)
    return status


def _run(argv):
    """``sphstudy argv`` as a process would end it: its exit status, tracebacks printed."""
    from .cli import main

    try:
        return main(argv)
    except SystemExit as end:  # argparse's --help and usage errors
        if end.code is None or isinstance(end.code, int):
            return end.code or 0
        print(end.code, file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("sphstudy: interrupted: its job has ended", file=sys.stderr)
        return 130
    except Exception:
        traceback.print_exc()
        return 1


def _send(connection, **message):
    connection.sendall(json.dumps(message).encode() + b"\n")


def _log(line):
    print(f"{time.strftime('%H:%M:%S')} {line}", file=sys.stderr, flush=True)


# --- started by the Snakefile ----------------------------------------------------------------------

_started = []  # (process, folder) of the server this process started


def start(log, threads=1):
    """Start a server for the jobs of this process (Snakemake's ``onstart``), logging to ``log``:
    its socket in a new private folder, named in $SPHSTUDY_SERVER, which jobs inherit. The server
    gets the thread variables Snakemake gives a job of ``threads`` threads, so that such jobs match
    it. Nothing is started when $SPHSTUDY_NO_SERVER is set."""
    if os.environ.get(NO_SERVER_ENV) or _started:
        return
    folder = tempfile.mkdtemp(prefix="sphstudy-server-")
    path = os.path.join(folder, "socket")
    environ = dict(os.environ, **thread_variables(threads))
    environ.pop(ENV, None)
    Path(log).parent.mkdir(parents=True, exist_ok=True)
    with open(log, "w") as out:
        process = subprocess.Popen(
            [sys.executable, "-m", "sphstudy.server", "--socket", path, "--parent", str(os.getpid())],
            env=environ, stdin=subprocess.DEVNULL, stdout=out, stderr=subprocess.STDOUT,
            start_new_session=True)  # not interrupted by a Ctrl-C meant for Snakemake's jobs
    _started.append((process, folder))
    atexit.register(stop)
    deadline = time.monotonic() + 10.0
    while not os.path.exists(path) and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    if os.path.exists(path):
        os.environ[ENV] = path


def stop():
    """Stop the server ``start`` started, if any (Snakemake's ``onsuccess`` and ``onerror``)."""
    while _started:
        process, folder = _started.pop()
        process.terminate()
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
        shutil.rmtree(folder, ignore_errors=True)
    os.environ.pop(ENV, None)


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m sphstudy.server", description=__doc__.splitlines()[0])
    p.add_argument("--socket", required=True, help="the Unix socket to listen on")
    p.add_argument("--parent", type=int, help="stop when the process with this pid (the Snakemake "
                   "that started the server) is no longer this one's parent")
    args = p.parse_args(argv)
    serve(args.socket, args.parent)


if __name__ == "__main__":
    main()
