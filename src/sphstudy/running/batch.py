"""Batches: many cases solved in one process, each written to its own file as ``sphstudy run`` would.

A study case costs far less than starting Python with numpy, scipy and numba, so the Snakefile
groups a config's cases into batches and runs each batch as one job, ``sphstudy batch FILE...``.
The files name the cases (``case_from_name``), so a batch's membership appears in no rule's
command, parameters or inputs: Snakemake reruns a batch only when one of its files is missing or
outdated, and regrouping a config leaves the cases that moved alone.

Grouping (``plan``) follows the work and is stable: a study is cut into ceil(estimated work /
target) batches (``cost.estimated_seconds``), and each case picks its batch by a jump consistent hash of
its name (Lamping & Veach 2014). Adding a case therefore changes only the batch it lands in, and
when the study needs one batch more, only cases moving into the new batch change batch. Hashing
mixes cheap and costly cases, so batches of many cases carry about equal work.

A batch that runs again (a case added to it, a file of it deleted, an interrupted run resumed)
keeps the files of it that are finished and current (``finished``: sealed, intact, written by this
very code, holding their case) and runs only the others; the Snakefile marks its files ``update``
so that Snakemake leaves them in place for it (also when forced: -F reruns the batches, and
their current files stay). A file deleted is run again.
"""
import hashlib
import math
import re
import shlex
import sys
import time
from functools import partial
from pathlib import Path

from ..cases.cost import estimated_seconds, threads_for
from ..cases.names import case_from_name, cli_args
from ..common.parameters import CaseError
from ..common.workers import end_with_starter, in_processes, use_threads

# Default estimated work per batch (s): several process start-ups' worth, so start-up stays a
# small part of a batch, while a default study still has a batch for each of two cores.
TARGET_SECONDS = 10.0
def jump_hash(key, buckets):
    """Jump consistent hash (Lamping & Veach 2014): a bucket in [0, buckets) for the 64-bit ``key``;
    going from b to b + 1 buckets moves only the keys that land in the new bucket."""
    b, j = -1, 0
    while j < buckets:
        b = j
        key = (key * 2862933555777941757 + 1) % 2**64
        j = int((b + 1) * (2**31 / ((key >> 33) + 1)))
    return b


def _key(name):
    return int.from_bytes(hashlib.sha256(name.encode()).digest()[:8], "little")


def plan(cases, target_seconds=TARGET_SECONDS):
    """{batch name: [cases]} for ``cases``: ceil(estimated work / ``target_seconds``) batches, each
    case in the one its name hashes to (see the module doc). Names are ``batch_<index>``, valid
    Snakemake rule names; cases keep their given order."""
    if not target_seconds > 0:
        raise ValueError(f"target_seconds = {target_seconds!r}: must be > 0")
    count = max(1, math.ceil(sum(map(estimated_seconds, cases)) / target_seconds))
    batches = {}
    for case in cases:
        batches.setdefault(f"batch_{jump_hash(_key(case.name()), count)}", []).append(case)
    return dict(sorted(batches.items(), key=lambda item: int(item[0].split("_")[1])))


def names_other_than(cases, suffix=".nc"):
    """A regular expression for a wildcard followed by ``suffix`` at the end of a path: any file
    stem but the names of ``cases``."""
    names = "|".join(re.escape(case.name()) for case in cases)
    return f"(?!(?:{names}){re.escape(suffix)}$)[^/]+" if names else "[^/]+"


def not_in_study(stem, study_name, folder):
    """Raise the error that explains how to make the case file ``folder``/``stem``.nc, which no
    batch of the study ``study_name`` makes: add it to a config, or run it alone with the command
    given."""
    path = f"{folder}/{stem}.nc"
    try:
        command = shlex.join(["sphstudy", "run", *cli_args(case_from_name(stem)), "-o", path])
    except CaseError as error:
        raise CaseError(f"{path}: not a case of study {study_name!r}, and {error}") from None
    raise CaseError(f"{path}: not a case of study {study_name!r}; add it to that "
                    f"config (or pass another with --configfile), or run it alone: {command}")


def _solve_and_write(path, cores, allow_large):
    """Run the case that ``path`` names on numba threads for ``cores`` (``cost.threads_for``) and
    write it there (a failure record if it is refused or unstable); one line for the batch's log."""
    from ..files.netcdf import write_case
    from .solver import RunFailure, solve

    case = case_from_name(Path(path).stem, allow_large=allow_large)
    use_threads(threads_for(case, cores))
    try:
        data = solve(case)
    except RunFailure as failure:
        write_case(failure.record, path)
        return f"{case.name()}: {failure}; failure record written"
    write_case(data, path)
    a = data.attrs
    errors = data.data_vars["max_abs_error"][1]
    return (f"{case.name()}: completed, max |error| at t = {case.t_end:g} s {errors[-1]:.4f} %, "
            f"build {a['build_seconds']:.3f} s, solve {a['solve_seconds']:.3f} s")


# Parameters that choose which compiled loops a case runs (numba compiles each once per signature).
KIND = ("scene", "method", "laplacian", "kernel", "integrator", "ghost")


def warm(cases, log=sys.stdout):
    """Compile (or load from numba's cache) the loops ``cases`` run, once per machine at a time:
    holding a lock in numba's cache folder, solve a small copy (n = 5 where valid) of one case of
    each kind (KIND, and whether h varies or particles jitter). Two batches starting together on a
    cold cache then compile side by side no more: the second waits, and loads what the first
    compiled. Without a lock (a file system that refuses it) it warms without one."""
    import fcntl

    from ..common.jit_cache import cache_dir
    from .solver import solve

    kinds = {}
    for case in cases:
        key = (*(getattr(case, name) for name in KIND), case.h_wall_ratio != 1, case.jitter > 0)
        kinds.setdefault(key, case)
    start = time.perf_counter()
    folder = cache_dir()
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / "warm.lock", "a") as lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX)
        except OSError:
            pass
        waited = time.perf_counter() - start
        for case in kinds.values():
            for n in (5, 11, case.n):
                try:
                    small = case.replace(n=n) if n < case.n else case
                    break
                except CaseError:
                    continue
            try:
                solve(small)
            except Exception:  # noqa: BLE001  (refused, unstable, or a bug the real case reports)
                pass
    print(f"[warm, {time.perf_counter() - start:.1f} s] {len(kinds)} kind(s) of case compiled or "
          f"loaded (waited {waited:.1f} s for the lock)", file=log, flush=True)


def finished(path, case):
    """Whether the file at ``path`` already holds the result of ``case``, so that its batch need
    not run it again: sealed and intact (``io.verify``), written by this code (this sphstudy
    version and commit, ``provenance.git_commit``: a checkout's local changes show only as
    "+dirty"), holding the case its name says (the Case rebuilt from its attributes has
    ``case``'s name), and completed, or a failure record made with the same ``allow_large`` (a
    refusal for size depends on it)."""
    import netCDF4
    import numpy as np

    from ..cases.case import PARAMETERS, Case
    from ..files.netcdf import CorruptFile, verify
    from ..common.provenance import VERSION, git_commit

    try:
        verify(path)
        with netCDF4.Dataset(path) as nc:
            attrs = {key: nc.getncattr(key) for key in nc.ncattrs()}
        held = Case(**{name: attrs[name].item() if isinstance(attrs[name], np.generic) else attrs[name]
                       for name in PARAMETERS if name in attrs})
    except (CorruptFile, OSError, CaseError, TypeError, ValueError):
        return False
    return (attrs.get("sphstudy_version") == VERSION and attrs.get("sphstudy_commit") == git_commit()
            and held.name() == case.name()
            and (attrs.get("status") == "completed" or bool(held.allow_large) == case.allow_large))


def run(paths, jobs=1, log=sys.stdout, allow_large=False):
    """Solve the cases named by the files ``paths`` and write each to its path, one line per case
    to ``log`` as each ends. ``allow_large`` is not in a name, so the batch is told it (the
    Snakefile: when a case of the batch allows it); without it a case too large for the machine
    the batch runs on is refused there, with a failure record. With ``jobs`` > 1 cores the cases
    run in that many worker processes (``workers``: one numba thread each, ended with the batch),
    and a batch of one case on threads for its work per step (``cost.threads_for``). A case that
    fails with an error other than a refusal or instability is reported and the batch goes on;
    returns the number of such cases. A file that is already ``finished`` is kept, not run
    again."""
    paths = [str(path) for path in paths]
    cases = {}
    for path in paths:  # every name is checked before any case runs
        if Path(path).suffix != ".nc":
            raise CaseError(f"{path}: a case file's name is <case name>.nc (netCDF), e.g. "
                            "plate_n41_h1.28_ghost1.nc")
        cases[path] = case_from_name(Path(path).stem, allow_large=allow_large)
    kept = [path for path, case in cases.items() if Path(path).is_file() and finished(path, case)]
    for path in kept:
        print(f"[kept] {cases[path].name()}: finished and current, not run again", file=log, flush=True)
    paths = [path for path in paths if path not in kept]
    if not paths:
        return 0
    warm([cases[path] for path in paths], log)
    start = time.perf_counter()
    if jobs > 1 and len(paths) > 1:
        lines = in_processes(partial(_guarded, cores=1, allow_large=allow_large), paths, jobs,
                             unordered=True)
    else:
        lines = (_guarded(path, jobs, allow_large) for path in paths)
    failed, written = 0, set()
    try:
        for k, (ok, line, path) in enumerate(lines, start=1):
            failed += not ok
            if ok:
                written.add(path)
            print(f"[{k}/{len(paths)}, {time.perf_counter() - start:.1f} s] {line}", file=log, flush=True)
    except BaseException as stop:  # Ctrl-C, SIGTERM: say what is on disk, for the CLI's one line
        stop.outcome = interrupted_outcome(paths, written)
        raise
    return failed


def interrupted_outcome(paths, written):
    """The end of the line a batch stopped part way prints: how many of its files were written and
    the names of those that were not (each file is written whole or not at all)."""
    missing = [Path(path).stem for path in paths if path not in written]
    if not missing:
        return f"all {len(paths)} case files written"
    return (f"{len(written)} of {len(paths)} case files written; not written: "
            f"{', '.join(missing)}")


def _guarded(path, cores, allow_large):
    """(True, line, path) of ``_solve_and_write``, or (False, the error, path) for an unexpected failure, so
    that one case's bug or memory error does not stop the rest of its batch."""
    try:
        return True, _solve_and_write(path, cores, allow_large), path
    except Exception as error:  # noqa: BLE001  (reported, counted, and the job then fails)
        return False, f"{Path(path).stem}: FAILED: {type(error).__name__}: {error}", path


def add_command(sub):
    """The ``sphstudy batch`` subcommand (the Snakefile's job for a batch of cases)."""
    parser = sub.add_parser("batch", help="run the cases named by case files and write each one")
    parser.add_argument("files", nargs="+", help="case files to write, each named "
                        "<case name>.nc (the name says the case, e.g. plate_n41_h1.28_ghost1.nc)")
    parser.add_argument("--jobs", type=int, default=1, help="cores: above 1, cases run in that many "
                        "worker processes (default: 1, one after another)")
    parser.add_argument("--allow-large", action="store_true", help="run cases over this machine's "
                        "memory or the step limit (the config's allow_large; not in a file name)")
    parser.set_defaults(handler=_command)


def _command(args):
    if args.jobs < 1:
        print(f"sphstudy batch: --jobs {args.jobs}: must be a whole number >= 1", file=sys.stderr)
        return 2
    end_with_starter()  # its cases (or its workers, which end with it) stop when Snakemake does
    failed = run(args.files, args.jobs, allow_large=args.allow_large)
    if failed:
        print(f"sphstudy batch: {failed} of {len(args.files)} cases failed (see above)",
              file=sys.stderr)
        return 1
    return 0
