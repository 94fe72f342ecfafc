"""netCDF output: atomic writes and reading back."""
import os
import tempfile
from pathlib import Path

import xarray as xr


def write_case(ds, path):
    """Write ``ds`` to ``path`` atomically: a temporary file in the same folder, then a rename, so an
    interrupted write never leaves a file at ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(handle)
    try:
        ds.to_netcdf(tmp, engine="netcdf4", format="NETCDF4")
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def read_case(path):
    """The dataset of one case file, loaded into memory (the file is closed on return)."""
    with xr.open_dataset(path, engine="netcdf4") as ds:
        return ds.load()
