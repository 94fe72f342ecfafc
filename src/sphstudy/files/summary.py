"""A case file's summary, read cheaply for ``sphstudy info``: its global attributes and per-time
errors, with netCDF4 alone (no xarray), whatever state the file is in (its checksum is checked
apart, ``netcdf.verify``); and an attribute's value as text."""
from pathlib import Path

import numpy as np

from .netcdf import CorruptFile

# The per-time variables a summary holds, those of them a file has.
SERIES = ("time", "centre_error", "max_abs_error", "rms_error")


def read_summary(path):
    """(attributes, series) of the case file at ``path``: its global attributes ({name: value}) and
    the SERIES it holds ({name: array}). Raises CorruptFile in one line for a folder, a missing
    file, a file that is not netCDF or not a sphstudy case file (no status attribute)."""
    import netCDF4

    path = Path(path)
    if path.is_dir():
        raise CorruptFile(f"{path}: is a folder; give one case file (e.g. {path / '<case name>.nc'})")
    try:
        with netCDF4.Dataset(path) as nc:
            attrs = nc.__dict__
            series = {name: np.asarray(nc.variables[name][...]) for name in SERIES if name in nc.variables}
    except FileNotFoundError:
        raise CorruptFile(f"{path}: no such file") from None
    except OSError as error:
        raise CorruptFile(f"{path}: not a netCDF file ({error})") from None
    if "status" not in attrs:
        raise CorruptFile(f"{path}: not a sphstudy case file (it has no status attribute)")
    return attrs, series


def attribute_text(value):
    """An attribute as text: numbers in their shortest form, arrays as their items."""
    if isinstance(value, np.ndarray):
        return " ".join(attribute_text(v) for v in value.ravel())
    return f"{value:g}" if isinstance(value, (float, np.floating)) else str(value)
