"""sphstudy: SPH transient heat conduction on a plate, and the smoothing-length study around it."""
from .common.provenance import VERSION as __version__

# Every name is imported on first use (PEP 562): ``import sphstudy`` (as the Snakefile does to plan a
# study) loads neither numba nor scipy, and a single run never imports the study's pandas and xarray.
_MODULES = {"Case": "cases.case", "CaseError": "cases.case", "CaseData": "files.netcdf",
            "read_case": "files.netcdf", "write_case": "files.netcdf", "run_case": "running.solver",
            "solve": "running.solver", "load_runs": "study.table", "load_table": "study.table"}

__all__ = [*_MODULES, "__version__"]


def __getattr__(name):
    if name in _MODULES:
        from importlib import import_module

        return getattr(import_module(f".{_MODULES[name]}", __name__), name)
    raise AttributeError(f"module 'sphstudy' has no attribute {name!r}")


def __dir__():
    return sorted([*globals(), *_MODULES])
