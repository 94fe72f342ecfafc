"""``sphstudy info``'s report of one case file: its parameters (those its case uses, the ones not
at their default marked), status, errors, limits, timings, provenance and checksum, and whether it
passes what ``sphstudy table`` checks of it (``table.check_case_file``)."""
import dataclasses

import numpy as np

from ..cases.case import PARAMETERS, Case
from ..common.parameters import CaseError, Flag
from ..files.netcdf import CHECKSUM, CorruptFile, verify
from ..files.summary import attribute_text, read_summary
from .table import check_case_file

# The parameters that are true or false (netCDF stores them as 1 / 0).
FLAGS = {name for name, declared in PARAMETERS.items() if isinstance(declared.check, Flag)}
# The other attributes a report shows, in groups: {title: whether an attribute belongs to it}.
GROUPS = {"limits": lambda key: key.startswith(("dt_", "lambda_")) or key == "max_overshoot",
          "timings": lambda key: key.endswith("_seconds") or key in ("n_steps", "numba_threads"),
          "provenance": lambda key: key.endswith("_version") or key in (
              "sphstudy_commit", "host_machine", "date_created")}


def report(path):
    """(text, problem): the report of the case file at ``path``, and the CorruptFile it fails with
    after its text is shown (its checksum, or what the table checks), None if it passes. Raises
    CorruptFile at once for a path that holds no case file to report on (``read_summary``)."""
    attrs, series = read_summary(path)
    fields = [f.name for f in dataclasses.fields(Case)]
    try:
        case = Case(**{name: attrs[name] for name in fields if name in attrs})
        changed = case.changes()
    except CaseError:
        case, changed = None, {}
    shown = [name for name in fields if name in attrs and (case is None or case.uses(name)[0])]
    lines = [f"{path}: {attrs.get('title', 'sphstudy case')}", f"status: {attrs['status']}"]
    if "reason" in attrs:
        lines.append(f"reason: {attrs['reason']}")
    lines.append("parameters (* not the default):")
    lines += [f"  {'*' if name in changed else ' '} {name} = "
              f"{_flag_text(attrs[name]) if name in FLAGS else attribute_text(attrs[name])}" for name in shown]
    if "time" in series:
        lines.append("errors (percent of Ti):")
        lines += [f"  t = {t:g} s: centre {series['centre_error'][k]:+.4f}, max |error| "
                  f"{series['max_abs_error'][k]:.4f}, RMS {series['rms_error'][k]:.4f}"
                  for k, t in enumerate(np.atleast_1d(series["time"]))]
    for title, belongs in GROUPS.items():
        lines.append(f"{title}:")
        lines += [f"    {key} = {attribute_text(value)}" for key, value in attrs.items()
                  if belongs(key) and key not in fields]
    try:
        verify(path)
    except CorruptFile as error:
        return "\n".join(lines + ["checksum: FAILED"]), error
    text = "\n".join(lines + [f"checksum: OK ({CHECKSUM} {attrs[CHECKSUM][:16]}...)"])
    try:
        check_case_file(path, attrs)
    except CorruptFile as error:
        return text, error
    return text, None


def _flag_text(value):
    """A flag attribute (1 / 0) as true / false."""
    return "true" if int(value) else "false"
