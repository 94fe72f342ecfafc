"""sphstudy: SPH transient heat conduction on a plate, and the smoothing-length study around it."""
__version__ = "0.1.0"

from . import jit_cache  # noqa: E402,F401  (before any jitted module: sets numba's cache folder)
from .case import Case, CaseError  # noqa: E402
from .io import read_case, write_case  # noqa: E402
from .solver import run_case  # noqa: E402
from .study import load_runs, load_table  # noqa: E402

__all__ = ["Case", "CaseError", "run_case", "write_case", "read_case", "load_runs", "load_table",
           "__version__"]
