"""Where numba caches the compiled loops: a folder keyed by the source of every jitted module.

numba invalidates a cached function only when its own file changes, not when a jitted function it
calls (in another module) does: after an edit of ``spmv.py`` the integrators would load stale code.
Keying the folder on all jitted sources makes any edit start a fresh cache. Imported before them.
"""
import hashlib
import os
from pathlib import Path

import numba

JITTED_MODULES = ("neighbours.py", "spmv.py", "integrators.py", "advection.py", "moving.py")


def cache_dir(package=Path(__file__).parent):
    """<NUMBA_CACHE_DIR or the package's __pycache__>/numba-<hash of the jitted sources>."""
    digest = hashlib.sha256(b"".join((package / name).read_bytes() for name in JITTED_MODULES))
    user = os.environ.get("NUMBA_CACHE_DIR")
    base = Path(user) if user else package / "__pycache__"
    return base / f"numba-{digest.hexdigest()[:16]}"


numba.config.CACHE_DIR = str(cache_dir())
