"""Worker processes that end with the process that started them, numba's threads and BLAS's.

A process outlives a parent killed by SIGKILL until its work ends (a case of a batch, a
reference, a root search of ``optimise``: up to minutes), computing results nobody will collect:
joblib's workers, and a Snakemake job that computes in its own process (``sphstudy reference``,
``sphstudy batch --jobs 1``). ``end_with_starter`` starts, once per process, a watcher thread
that ends the process within ``POLL_SECONDS`` of the process that started it going: each task of
``in_processes`` calls it in its worker, and those commands at their start. The starter is the
parent at that moment (an interactive shell, for a command typed there), or, through a shell that
only runs a command string (``bash -c``, as Snakemake runs every job), that shell's starter: the
shell stays alive while it waits for the job, so only its own parent changing shows Snakemake
gone. The process then ends as if killed: a case file it was writing is left as a temporary file
of a dead process, which the next write of that case removes (``io.atomic_path``), so nothing
half written is ever read. (A command started with ``nohup`` whose shell exits ends too.)

BLAS runs on one thread in every process of the command (``BLAS_THREADS``), set on import: the CLI
imports this module before numpy, which reads the setting once, when it loads OpenBLAS (without
threadpoolctl, not installed, nothing changes it later); worker processes inherit it.
"""
import os
import threading
import time
from pathlib import Path

# OpenBLAS (numpy's and scipy's) and MKL read these when loaded. One thread: a dense eigenvalue
# (``stability.dt_limit``) is then the same bits at any thread count (OpenBLAS shares a product's
# sums among its threads, which round otherwise: dt_limit differed by one ulp between one and two
# threads), and cases run in parallel processes instead. Not OMP_NUM_THREADS: numba's OpenMP
# threading layer reads it, and numba's threads are set per case (``use_threads``).
BLAS_THREADS = {"OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
os.environ.update(BLAS_THREADS)

# How often a process checks that its starter is alive (s): a system call or a /proc read per
# link, twice a second.
POLL_SECONDS = 0.5
_watched = []  # the (child, parent) links this process watches, once it does


def in_processes(function, items, jobs, unordered=False):
    """``function`` applied to each of ``items`` in ``jobs`` joblib worker processes, as a
    generator of the results (in the order of ``items``, or as each ends with ``unordered``)."""
    from joblib import Parallel, delayed

    items = list(items)
    parallel = Parallel(n_jobs=max(1, min(jobs, len(items))),
                        return_as="generator_unordered" if unordered else "generator")
    return parallel(delayed(_in_worker)(os.getpid(), function, item) for item in items)


def _in_worker(parent, function, item):
    end_with_starter(parent)
    return function(item)


# Shells that run a command string (``-c``) and wait for it: not a job's starter, but its go-between.
_SHELLS = {"sh", "bash", "dash", "zsh", "ksh"}


def end_with_starter(parent=None):
    """Start, once per process, the thread that ends this process (exit status 1, no clean-up)
    once the process that started it is gone (see the module doc): ``parent`` (a worker is told
    its batch's pid), else this process' parent now, or the starter of the ``-c`` shells between."""
    if _watched:
        return
    links = [(os.getpid(), os.getppid() if parent is None else parent)]
    while _runs_a_command_string(links[-1][1]):
        shell = links[-1][1]
        links.append((shell, _parent_of(shell)))
    _watched.append(links)
    threading.Thread(target=_end_with, args=(links,), name="end-with-starter", daemon=True).start()


def _parent_of(pid):
    """The parent of process ``pid`` (Linux's /proc), None when it is gone or unreadable."""
    if pid == os.getpid():
        return os.getppid()
    try:
        return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])
    except (OSError, IndexError, ValueError):
        return None


def _runs_a_command_string(pid):
    """Whether process ``pid`` is a shell running ``-c`` (False where /proc does not say)."""
    try:
        argv = Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace").split("\0")
    except OSError:
        return False
    return pid > 1 and Path(argv[0]).name.lstrip("-") in _SHELLS and "-c" in argv[1:]


def _end_with(links):
    """End this process once a (child, parent) link of ``links`` breaks: the child is then a
    child of init or of a subreaper, or gone."""
    while all(_parent_of(child) == parent for child, parent in links):
        time.sleep(POLL_SECONDS)
    os._exit(1)


def use_threads(count):
    """Run numba's parallel loops on ``count`` threads, at most as many as numba started with."""
    import numba

    numba.set_num_threads(min(count, numba.config.NUMBA_NUM_THREADS))


def physical_memory():
    """This machine's memory (bytes)."""
    return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
