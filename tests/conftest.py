"""Shared fixtures: a folder of tiny case files, completed and failed."""
import signal

import pytest
import xarray as xr

from sphstudy import Case, run_case, write_case
from sphstudy.solver import case_attributes
from sphstudy.table import TABLE_TITLE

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
