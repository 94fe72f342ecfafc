"""Software versions and run metadata stored in every output file."""
import datetime
import platform
import sys
from importlib.metadata import PackageNotFoundError, version

_DEPENDENCIES = ("numpy", "scipy", "numba", "xarray", "netCDF4", "pandas")


def software_versions():
    """{'python_version': ..., 'numpy_version': ..., ...} for the packages a result depends on."""
    versions = {"python_version": sys.version.split()[0]}
    for name in _DEPENDENCIES:
        try:
            versions[f"{name}_version"] = version(name)
        except PackageNotFoundError:
            versions[f"{name}_version"] = "not installed"
    return versions


def run_metadata():
    """Host and UTC creation time: where and when a result was made."""
    return {
        "host_machine": f"{platform.node()} ({platform.machine()}, {platform.processor() or 'cpu'})",
        "date_created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }
