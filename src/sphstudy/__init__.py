"""sphstudy: SPH transient heat conduction on a plate, and the smoothing-length study around it."""
__version__ = "0.1.0"

from . import jit_cache  # noqa: E402,F401  (before any jitted module: sets numba's cache folder)
from .case import Case, CaseError  # noqa: E402
from .io import CaseData, read_case, write_case  # noqa: E402
from .solver import run_case, solve  # noqa: E402

__all__ = ["Case", "CaseError", "CaseData", "run_case", "solve", "write_case", "read_case",
           "load_runs", "load_table", "__version__"]

# The study's loaders need pandas and xarray, which a single run does without: imported on first use.
_STUDY = ("load_runs", "load_table")


def __getattr__(name):
    if name in _STUDY:
        from . import study

        return getattr(study, name)
    raise AttributeError(f"module 'sphstudy' has no attribute {name!r}")
