"""netCDF files: atomic writes sealed with a checksum of their whole content (every variable with its
dimensions, and every attribute), and reading back with xarray.

A case's content travels as ``CaseData`` (xarray's constructor form) and is written with netCDF4
directly, so that a study job never imports xarray and pandas (a large part of its start-up); xarray
reads the files back, and ``CaseData.to_xarray`` gives the same dataset in memory.

A write goes to a temporary file ``<name>.sphstudy-tmp-<host>-<pid>-<random>`` next to its target,
renamed into place when complete. Ctrl-C, and SIGTERM and SIGHUP once
``common.signals.catch_termination`` ran, raise an exception in the writer, which removes its
temporary file; a SIGKILL leaves it behind, and the next write of the same target, or
``sphstudy clean`` (``leftovers``), removes such files once their process is gone. Output paths
are checked before a command runs in ``files.paths``.
"""
import glob
import hashlib
import os
import re
import secrets
import shutil
import socket
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

# The global attribute holding the sha256 of a file's whole content (``content_digest``): every
# variable with its dimensions' names in order, every variable's attributes and every global
# attribute but itself.
CHECKSUM = "sha256"
# The attribute older versions sealed with: a digest of the variables only (attributes could be
# edited unseen). A file that has it and not CHECKSUM is reported as needing a rerun.
FIELDS_ONLY_CHECKSUM = "fields_sha256"
# What a temporary file's name adds to its target's: TEMP_MARK, the writer's host and pid (a process
# on another machine sharing the folder cannot be checked, so its files are never removed from here)
# and a random token.
TEMP_MARK = ".sphstudy-tmp-"
# The host is cut to HOST_CHARS characters so that the temporary name's length is bounded
# (``TEMP_SUFFIX_BYTES``): case names can then be limited once, whatever the machine.
HOST_CHARS = 24
_HOST = re.sub(r"[^A-Za-z0-9.-]", "_", socket.gethostname())[:HOST_CHARS]
# The most bytes a temporary name adds to its target's: the mark, host, '-', pid (Linux's
# largest pid has 7 digits), '-', 8 hex digits.
TEMP_SUFFIX_BYTES = len(TEMP_MARK) + HOST_CHARS + 1 + 7 + 1 + 8
_TEMP_NAME = re.compile(
    rf"^(?P<target>.+){re.escape(TEMP_MARK)}(?P<host>[A-Za-z0-9._-]+)-(?P<pid>\d+)-[0-9a-f]{{8}}$")


class CorruptFile(ValueError):
    """A file that is missing, not a readable netCDF (case) file, or whose content does not match
    its checksum; the message is one line naming it."""


@dataclass(frozen=True)
class CaseData:
    """A case file's content: ``{name: (dims, values, attrs)}`` of data variables and of
    coordinates, and the global attributes (numbers, strings or 1-D arrays)."""

    data_vars: dict
    coords: dict
    attrs: dict

    def to_xarray(self):
        """The content as an xarray Dataset (the one ``read_case`` gives back from its file)."""
        import xarray as xr

        return xr.Dataset(self.data_vars, coords=self.coords, attrs=self.attrs)

    def write_netcdf(self, path):
        """Write a NETCDF4 file in xarray's layout: dimension coordinates first, and a
        ``coordinates`` attribute naming the auxiliary coordinates on each data variable."""
        import netCDF4

        variables = {name: (_dims(dims), np.asarray(values), attrs)
                     for name, (dims, values, attrs) in {**self.coords, **self.data_vars}.items()}
        auxiliary = [name for name in self.coords if variables[name][0] != (name,)]
        with netCDF4.Dataset(path, "w", format="NETCDF4") as nc:
            for name in self.coords:
                if variables[name][0] == (name,):
                    nc.createDimension(name, variables[name][1].size)
            for name, (dims, values, attrs) in variables.items():
                fill = np.nan if values.dtype.kind == "f" else None  # xarray's default _FillValue
                variable = nc.createVariable(name, values.dtype, dims, fill_value=fill)
                variable[...] = values
                shared = ([c for c in auxiliary if set(variables[c][0]) <= set(dims)]
                          if name in self.data_vars else [])
                variable.setncatts({**attrs, **({"coordinates": " ".join(shared)} if shared else {})})
            nc.setncatts(self.attrs)


def _dims(dims):
    """Dimension names as a tuple (xarray also takes one name as a string)."""
    return (dims,) if isinstance(dims, str) else tuple(dims)


def write_case(data, path):
    """Write ``data`` (a ``CaseData`` or an xarray Dataset) to ``path`` atomically (``atomic_path``),
    sealed with the checksum of its content (``seal``)."""
    with atomic_path(path) as tmp:
        if isinstance(data, CaseData):
            data.write_netcdf(tmp)
        else:
            data.to_netcdf(tmp, engine="netcdf4", format="NETCDF4")
        seal(tmp)
    return Path(path)


@contextmanager
def atomic_path(path):
    """A temporary path next to ``path`` to write to, renamed to ``path`` with the mode the umask
    allows when the block ends without an error and removed otherwise, so that ``path`` is never
    left half written. Leftovers of earlier writes of ``path`` whose process is gone are removed
    first; a failed write (a full disk) is one OSError naming ``path``."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise OSError(f"cannot write {path}: {error.strerror or error}") from error
    for stale in leftovers(path.parent, target=path.name):
        stale.unlink(missing_ok=True)
    tmp = path.with_name(f"{path.name}{TEMP_MARK}{_HOST}-{os.getpid()}-{secrets.token_hex(4)}")
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except (OSError, RuntimeError) as error:  # netCDF4 raises RuntimeError("NetCDF: HDF error")
        tmp.unlink(missing_ok=True)
        if isinstance(error, RuntimeError) and not str(error).startswith("NetCDF:"):
            raise
        if str(error).startswith("cannot write "):  # another file's write, nested in this one's
            raise
        free = shutil.disk_usage(path.parent).free
        raise OSError(f"cannot write {path}: {error} ({free / 1e6:.3g} MB free on its disk)") from error
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _umask():
    """The process's umask: from /proc (Linux, read-only), else by setting and restoring it, which
    is racy if another thread creates files meanwhile (a study runs its writes in one thread)."""
    try:
        with open("/proc/self/status") as status:
            return next(int(line.split()[1], 8) for line in status if line.startswith("Umask:"))
    except (OSError, StopIteration):
        mask = os.umask(0o022)
        os.umask(mask)
        return mask


def seal(path):
    """Store the checksum of the whole content of the netCDF file at ``path`` in it
    (``content_digest``)."""
    import netCDF4

    with netCDF4.Dataset(path, "a") as nc:
        if FIELDS_ONLY_CHECKSUM in nc.ncattrs():  # carried over from an older file's dataset
            nc.delncattr(FIELDS_ONLY_CHECKSUM)
        nc.setncattr(CHECKSUM, content_digest(nc))


def content_digest(nc, dimensions=True):
    """sha256 (hex) of an open ``netCDF4.Dataset``: every global attribute but CHECKSUM (the
    parameters, status, outcome, limits, timings, versions), then every variable (``fields_digest``,
    its dimensions' names in order among them) with its attributes, each in name order. Nothing of
    a file is outside it but the checksum itself: timings and run metadata are sealed too, since a
    study's table holds them (timing figures, speed against error). A rerun of a case has the same
    fields (``fields_digest``) but, through its timings and date, another checksum.
    ``dimensions=False``: the digest of older versions (``fields_digest``)."""
    digest = hashlib.sha256()
    _update_attributes(digest, "", {key: nc.getncattr(key) for key in nc.ncattrs() if key != CHECKSUM})
    digest.update(fields_digest(nc, dimensions).encode())
    for name in sorted(nc.variables):
        variable = nc.variables[name]
        _update_attributes(digest, name, {key: variable.getncattr(key) for key in variable.ncattrs()})
    return digest.hexdigest()


def _update_attributes(digest, owner, attrs):
    """Feed ``attrs`` ({name: value}) of variable ``owner`` ('' for the file) to ``digest``: each
    name, type, shape and value, in name order, so no two different sets give the same bytes."""
    for key in sorted(attrs):
        value = attrs[key]
        if isinstance(value, str):
            kind, data, shape = "str", value.encode("utf-8", "surrogatepass"), ()
        else:
            array = np.asarray(value)
            if array.dtype.kind in "OU":
                kind, data = "strs", "\0".join(map(str, array.ravel())).encode("utf-8", "surrogatepass")
            else:
                kind, data = array.dtype.str, np.ascontiguousarray(array).tobytes()
            shape = array.shape
        digest.update(f"attr\0{owner}\0{key}\0{kind}\0{shape}\0{len(data)}\0".encode())
        digest.update(data)


def fields_digest(nc, dimensions=True):
    """sha256 (hex) of every variable of an open ``netCDF4.Dataset`` as stored (no masking or
    scaling): name, type, dimensions (names in order), shape and values, in name order: what a
    rerun of a case reproduces bit for bit (``content_digest`` seals it with the attributes). The
    dimensions say which axis is which (x and y swapped, the values are read transposed); without
    them (``dimensions=False``) it is the digest older versions sealed."""
    digest = hashlib.sha256()
    for name in sorted(nc.variables):
        variable = nc.variables[name]
        variable.set_auto_maskandscale(False)
        values = np.asarray(variable[...])
        if values.dtype.kind in "OU":  # variable-length strings
            kind, data = "str", "\0".join(map(str, values.ravel())).encode()
        else:
            kind, data = values.dtype.str, np.ascontiguousarray(values).tobytes()
        axes = f"{tuple(variable.dimensions)!r}\0" if dimensions else ""
        digest.update(f"{name}\0{kind}\0{axes}{values.shape}\0{len(data)}\0".encode())
        digest.update(data)
    return digest.hexdigest()


def verify(path):
    """Raise ``CorruptFile`` (one line naming ``path``) unless the netCDF file at ``path`` exists, is
    readable and its content (variables and attributes) matches the checksum stored when it was
    written. A file sealed by an older sphstudy (its fields only, or not its dimensions) is reported
    as needing a rerun."""
    import netCDF4

    if Path(path).is_dir():
        raise CorruptFile(f"{path}: is a folder, not a netCDF file")
    try:
        with netCDF4.Dataset(path) as nc:
            attrs = nc.ncattrs()
            stored = nc.getncattr(CHECKSUM) if CHECKSUM in attrs else None
            old = FIELDS_ONLY_CHECKSUM in attrs
            actual = content_digest(nc)
            undimensioned = stored is not None and stored != actual and stored == content_digest(nc, False)
    except FileNotFoundError:
        raise CorruptFile(f"{path}: no such file") from None
    except (OSError, RuntimeError) as error:
        raise CorruptFile(f"{path}: not a readable netCDF file ({error})") from None
    if stored is None and old:
        raise CorruptFile(f"{path}: sealed by an older sphstudy ({FIELDS_ONLY_CHECKSUM} covers its "
                          f"fields, not its parameters and status); rerun its case")
    if stored is None:
        raise CorruptFile(f"{path}: not a sealed sphstudy file (no {CHECKSUM} attribute: written "
                          f"before checksums, or not by sphstudy); rerun what made it")
    if undimensioned:
        raise CorruptFile(f"{path}: sealed by an older sphstudy ({CHECKSUM} covers its values, not "
                          f"which dimension is which); rerun what wrote it")
    if stored != actual:
        raise CorruptFile(f"{path}: its content does not match its checksum {CHECKSUM} (a field or "
                          f"an attribute was changed, or the file damaged, after it was written); "
                          f"rerun its case")


def read_case(path):
    """The dataset of one case file, verified against its checksum (``verify``) and loaded into
    memory (the file is closed on return)."""
    import xarray as xr

    verify(path)
    with xr.open_dataset(path, engine="netcdf4") as ds:
        return ds.load()


def leftovers(folder, target=None):
    """Temporary files of interrupted writes under ``folder`` (recursively; or only those of the
    file named ``target`` in ``folder``) written on this machine by a process no longer alive: safe
    to delete."""
    folder = Path(folder)
    candidates = (folder.glob(f"{glob.escape(target)}{TEMP_MARK}*") if target is not None
                  else folder.rglob(f"*{TEMP_MARK}*"))
    found = []
    for candidate in candidates:
        match = _TEMP_NAME.match(candidate.name)
        if (match and match["host"] == _HOST and candidate.is_file()
                and not _alive(int(match["pid"]))):
            found.append(candidate)
    return sorted(found)


def _alive(pid):
    """Whether a process ``pid`` exists (on this machine)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process
        return True
    return True

