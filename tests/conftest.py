"""Shared fixtures: a folder of tiny case files, completed and failed; and the ``process`` marker
on every test that starts a process (see ``pytest_collection_modifyitems``)."""
import signal
import subprocess
import types
from pathlib import Path

import pytest
import xarray as xr

from sphstudy import Case, run_case, write_case
from sphstudy.running.solver import case_attributes
from sphstudy.study.table import TABLE_TITLE

# A suite started in the background by a shell without job control inherits SIGINT ignored, and
# so would every process a test starts: the tests that stop a run or a study with Ctrl-C need it
# back. A handler (unlike "ignored") is reset to the default in each process a test starts.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


def _tiny(**changes):
    return Case(**{"n": 11, "t_end": 1.0, "dt": 0.01, "times": (0.5,), **changes})


def _failure_record(case, status):
    """A failure record as SPEC'd for the stability work: the case's title and attributes, no fields."""
    return xr.Dataset(attrs={"title": f"sphstudy case {case.name()}", **case_attributes(case),
                             "status": status, "reason": "dt too large", "failed_step": 7,
                             "failed_time": 0.07})


@pytest.fixture(scope="module")
def runs_folder(tmp_path_factory):
    """Two completed cases (2 output times each), one failure record (3 times), one study table."""
    folder = tmp_path_factory.mktemp("runs")
    for ghost in (False, True):
        case = _tiny(h_over_dx=1.2, ghost=ghost)
        write_case(run_case(case), folder / "cases" / f"{case.name()}.nc")
    failed = _tiny(h_over_dx=1.2, ghost=False, dt=0.25, times=(0.25, 0.5))
    write_case(_failure_record(failed, "unstable"), folder / "cases" / f"{failed.name()}.nc")
    xr.Dataset({"centre_error": ("x", [1.0])}, attrs={"title": TABLE_TITLE}).to_netcdf(
        folder / "errors.nc")
    return folder


TESTS = Path(__file__).resolve().parent
_STARTS = {}  # code object: whether it starts processes (False while being looked at: no cycles)


def _code_objects(code):
    """``code`` and every function, lambda or comprehension defined inside it."""
    yield code
    for constant in code.co_consts:
        if isinstance(constant, types.CodeType):
            yield from _code_objects(constant)


def starts_processes(function):
    """Whether ``function`` (a test, a fixture or a helper in tests/) uses the subprocess module
    (imports it, or names it or one of its functions), itself or through a function of tests/ it
    names: read from its code, not by running it."""
    function = getattr(function, "__func__", function)  # a test method
    if not isinstance(function, types.FunctionType):
        return False
    code = function.__code__
    if code not in _STARTS:
        _STARTS[code] = False
        _STARTS[code] = any(_uses_subprocess(name, function.__globals__)
                            for inner in _code_objects(code) for name in inner.co_names)
    return _STARTS[code]


def _uses_subprocess(name, namespace):
    """Whether a name in a function's code is the subprocess module (an import inside the function
    names it too), one of its functions, or a function of tests/ that starts processes."""
    used = namespace.get(name)
    if name == subprocess.__name__ or used is subprocess or getattr(used, "__module__", None) == subprocess.__name__:
        return True
    return (isinstance(used, types.FunctionType) and Path(used.__code__.co_filename).is_relative_to(TESTS)
            and starts_processes(used))


def pytest_collection_modifyitems(items):
    """Mark ``process`` every test that starts a process (an interpreter, snakemake, git, ...): by
    ``starts_processes`` on the test and on each fixture of tests/ it uses; a test whose processes
    the package starts for it (joblib workers) carries the marker itself. ``-m "not slow and not
    process"`` is the quick tier."""
    for item in items:
        fixtures = getattr(getattr(item, "_fixtureinfo", None), "name2fixturedefs", {})
        functions = [getattr(item, "function", None), *(d.func for defs in fixtures.values() for d in defs)]
        if any(starts_processes(f) for f in functions):
            item.add_marker(pytest.mark.process)
