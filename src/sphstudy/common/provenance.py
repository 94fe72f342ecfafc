"""Software versions and run metadata stored in every output file."""
import datetime
import functools
import json
import platform
import subprocess
import sys
from importlib.metadata import PackageNotFoundError, distribution, version
from pathlib import Path

# The package's version (``sphstudy.__version__``; pyproject.toml reads it here).
VERSION = "0.3.0"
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


@functools.cache
def git_commit(package=Path(__file__).parents[1]):
    """The git commit of the source tree sphstudy was imported from, with "+dirty" if the package's
    folder differs from it (modified or untracked files). An installed copy outside a checkout
    (a wheel, ``pip install .``) gives the commit recorded when it was built (``build_commit``);
    "unknown" where neither says. Asked once per process: a study of mixed code versions shows in
    its table."""

    def git(*args):
        return subprocess.run(["git", *args], cwd=package, capture_output=True, text=True,
                              check=True).stdout.strip()

    try:
        top = Path(git("rev-parse", "--show-toplevel")).resolve()
        if not (top / "src" / "sphstudy").resolve() == Path(package).resolve():
            return build_commit(package)  # an installed copy inside some other checkout
        commit = git("rev-parse", "HEAD")
        changed = git("status", "--porcelain", "--", ".")
    except (OSError, subprocess.CalledProcessError):
        return build_commit(package)
    return commit + ("+dirty" if changed else "")


def build_commit(package=Path(__file__).parents[1]):
    """The commit an installed copy was built from: the BUILD_COMMIT file setup.py writes into a
    build from a git checkout, else the commit pip records for an install from a git URL
    (``direct_url.json``, PEP 610), else "unknown"."""
    recorded = Path(package, "BUILD_COMMIT")
    if recorded.is_file():
        return recorded.read_text().strip() or "unknown"
    try:
        direct = json.loads(distribution("sphstudy").read_text("direct_url.json") or "{}")
    except (PackageNotFoundError, ValueError):
        return "unknown"
    return direct.get("vcs_info", {}).get("commit_id", "unknown")


def run_metadata():
    """Host, UTC creation time and numba's thread count: where, when and how a result was made
    (its timings depend on the threads)."""
    import numba

    return {
        "host_machine": f"{platform.node()} ({platform.machine()}, {platform.processor() or 'cpu'})",
        "date_created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "numba_threads": numba.get_num_threads(),
    }
