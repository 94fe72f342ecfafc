"""Where numba caches the compiled loops: a folder keyed by the source of every jitted module.

numba invalidates a cached function only when its own file changes, not when a jitted function it
calls (in another module) does: after an edit of ``spmv.py`` the integrators would load stale code.
Keying the folder on all jitted sources makes any edit start a fresh cache. Imported before them.
A cache numba cannot read is removed and compiled afresh (``recovering``).

Beside the loops, ``stored`` keeps the values of costly pure functions (the moving scenes' stability
limits) in <that folder>/stored, keyed on their arguments and on the source of the whole package:
no process recomputes them, and no edit of the code they call reads a stale value.
"""
import functools
import hashlib
import os
import sys
from pathlib import Path

import numba
from numba.core import caching

# The sources of the compiled code: every module with @njit functions, and the package modules they
# import, whose constants (kernel flags, support factors, scheme flags) numba freezes into it.
JITTED_MODULES = ("sph/compiled_kernels.py", "sph/moment_cholesky.py", "sph/compiled_moments.py",
                  "sph/neighbours.py", "sph/spmv.py", "stepping/loops.py", "motion/advection.py",
                  "motion/flows.py", "motion/neighbour_lists.py", "motion/heat.py", "motion/remedies.py",
                  "methods/spectral.py", "common/jit_cache.py", "sph/kernels.py",
                  "motion/grid_schemes.py", "methods/spectral_rules.py")


def cache_dir(package=Path(__file__).parents[1]):
    """<NUMBA_CACHE_DIR or the package's __pycache__>/numba-<hash of the jitted sources>."""
    digest = hashlib.sha256(b"".join((package / name).read_bytes() for name in JITTED_MODULES))
    user = os.environ.get("NUMBA_CACHE_DIR")
    base = Path(user) if user else package / "__pycache__"
    return base / f"numba-{digest.hexdigest()[:16]}"


numba.config.CACHE_DIR = str(cache_dir())


class CacheUnwritable(OSError):
    """numba could not write (or open) its cache: a full or read-only folder; the message says
    where."""


def _from_the_cache(error):
    """Whether ``error`` was raised while numba read or wrote its cache files."""
    frame = error.__traceback__
    while frame is not None:
        if frame.tb_frame.f_code.co_filename == caching.__file__:
            return True
        frame = frame.tb_next
    return False


def recovering(function):
    """``function``, run again once after its cache files are removed when numba cannot read
    them (garbage, empty or truncated files: a crash or a full disk while they were written),
    saying so on stderr; numba then compiles afresh. Only the files go, not the folders, so other
    processes using the cache miss it and compile (numba's own answer to a file removed under it).
    A cache numba cannot write is CacheUnwritable, one line naming the folder."""

    @functools.wraps(function)
    def call(*args, **kwargs):
        folder = Path(numba.config.CACHE_DIR)  # the folder numba was given at import
        try:
            return function(*args, **kwargs)
        except Exception as error:  # noqa: BLE001  (only the cache's own faults are handled)
            if not _from_the_cache(error):
                raise
            if isinstance(error, OSError):
                raise CacheUnwritable(f"cannot use numba's cache in {folder}: "
                                      f"{error.strerror or error}; free space there or set "
                                      "NUMBA_CACHE_DIR to a writable folder") from error
            fault = f"{type(error).__name__}: {error}"
        for path in folder.rglob("*.nb[ic]"):
            path.unlink(missing_ok=True)
        print(f"sphstudy: numba's cache in {folder} could not be read ({fault}); removed its "
              "files, compiling afresh", file=sys.stderr, flush=True)
        return function(*args, **kwargs)

    return call


@functools.cache
def package_digest(package=Path(__file__).parents[1]):
    """sha256 (hex) of every Python source of the package: any edit changes it."""
    sources = []
    for folder, subfolders, names in os.walk(package):
        subfolders[:] = [name for name in subfolders if name != "__pycache__"]  # numba's cache too
        sources += [Path(folder, name) for name in names if name.endswith(".py")]
    digest = hashlib.sha256()
    for path in sorted(sources):
        digest.update(str(path.relative_to(package)).encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def _stored_value(path):
    """The float stored in ``path``: a hex float and a newline (without it, the file is cut short)."""
    text = path.read_text()
    if not text.endswith("\n"):
        raise ValueError(f"{text[-40:]!r} has no newline at its end: cut short")
    return float.fromhex(text)


def stored(function):
    """``function`` (of arguments whose repr says all of them: str, int, float, bool; returning a
    float), its values kept as exact hex floats in <numba's cache folder>/stored/<name>-<key>, the
    key a hash of the arguments and ``package_digest``. A file written by another process is read
    instead of computing; one that cannot be read (damaged) is computed and written again, one
    that cannot be written (a full or read-only folder) is only computed: one line on stderr each.
    Writes go to a temporary file renamed into place, so concurrent processes read a whole value."""

    @functools.wraps(function)
    def call(*args):
        key = hashlib.sha256(f"{package_digest()} {function.__qualname__}{args!r}".encode())
        path = Path(numba.config.CACHE_DIR) / "stored" / f"{function.__name__}-{key.hexdigest()[:24]}"
        try:
            return _stored_value(path)
        except (FileNotFoundError, NotADirectoryError):  # not stored yet (or cannot be: below)
            pass
        except (OSError, ValueError) as error:
            print(f"sphstudy: the stored value {path} could not be read ({type(error).__name__}: "
                  f"{error}); computing it again", file=sys.stderr, flush=True)
        value = float(function(*args))
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            temporary = path.with_name(f"{path.name}.{os.getpid()}.tmp")
            temporary.write_text(value.hex() + "\n")
            temporary.replace(path)
        except OSError as error:
            print(f"sphstudy: cannot store {function.__name__}'s value in {path.parent} "
                  f"({error.strerror or error}); computed it", file=sys.stderr, flush=True)
        return value

    return call
