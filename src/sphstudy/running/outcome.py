"""What every case's run gives besides its fields: its parameters and provenance as attributes,
and the failure (``RunFailure``, with its record) of a case refused or stopped."""
import numpy as np

from ..cases.case import UNITS
from ..files.netcdf import CaseData
from ..common.provenance import VERSION, git_commit, run_metadata, software_versions


class RunFailure(Exception):
    """A case refused before stepping or stopped as unstable; ``record`` is its failure record."""

    def __init__(self, message, record):
        super().__init__(message)
        self.record = record


def provenance():
    """The versions, commit and run metadata every case file carries."""
    return {"sphstudy_version": VERSION, "sphstudy_commit": git_commit(), **software_versions(),
            **run_metadata()}


def failure_record(attrs, status, reason, failed_step=0, failed_time=0.0):
    """File content without fields, only the case's attributes and why it has no result."""
    return CaseData({}, {}, {**attrs, "status": status, "reason": reason,
                              "failed_step": int(failed_step), "failed_time": float(failed_time)})


def case_attributes(case):
    """The case parameters as netCDF attributes (booleans as 0/1, times as an array)."""
    attrs = {}
    for name, value in case.parameters().items():
        attrs[name] = int(value) if isinstance(value, bool) else (
            np.array(value) if isinstance(value, tuple) else value)
    attrs["units_of_parameters"] = ", ".join(f"{k}: {v}" for k, v in UNITS.items())
    return attrs
