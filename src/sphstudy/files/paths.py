"""Output paths checked before anything runs (``sphstudy run``, ``table``, ``figures``,
``optimise``), so that a path that cannot be written stops the command with one line
(``BadOutput``) before any computing; and ``CannotWrite``, an output that failed while being
written."""
import os
import tempfile
from pathlib import Path

# Longest file name (bytes) where the file system does not say (Linux's NAME_MAX).
NAME_MAX = 255


class BadOutput(Exception):
    """An output path that cannot be written (the message names the option and the path)."""


class CannotWrite(Exception):
    """An output that failed while being written (the message names it and the system's reason)."""


def check_output(option, path):
    """Raise BadOutput unless the file ``path`` (given as ``option``) can be written: not empty,
    not a folder, a name the file system takes, under a folder that exists or can be made, which
    takes a file (an unnamed one, made and dropped: the permission bits do not say that /proc or a
    read-only mount refuses one to root)."""
    if str(path) == "":
        raise BadOutput(f"{option} '': an empty path; give a file name")
    path = Path(path)
    ancestor = _existing_ancestor(path)
    if not ancestor.is_dir():
        raise BadOutput(f"{option} {path}: {ancestor} is a file, not a folder")
    longest = _name_max(ancestor)
    if len(os.fsencode(path.name)) > longest:
        raise BadOutput(f"{option} {path}: the file name has {len(os.fsencode(path.name))} bytes, "
                        f"over the file system's {longest}")
    if path.is_dir():
        raise BadOutput(f"{option} {path}: is a folder; give a file name (e.g. {path / 'out.nc'})")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise BadOutput(f"{option} {path}: cannot write in {ancestor} (permission denied)")
    try:
        with tempfile.TemporaryFile(dir=ancestor):
            pass
    except OSError as error:
        raise BadOutput(f"{option} {path}: cannot write in {ancestor} ({error.strerror or error})") from None


def check_folder(option, path):
    """Raise BadOutput unless ``path`` (given as ``option``) is a folder or can be made as one."""
    if str(path) == "":
        raise BadOutput(f"{option} '': an empty path; give a folder")
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise BadOutput(f"{option} {path}: is a file, not a folder")
    check_output(option, path / "figure")


def _existing_ancestor(path):
    """The nearest folder above ``path`` that exists (or the file in its way)."""
    ancestor = path.parent
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    return ancestor


def _name_max(folder):
    try:
        return os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError):
        return NAME_MAX
