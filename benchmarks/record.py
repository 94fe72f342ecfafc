"""Benchmarks write their own tables: ``recorded(name)`` copies what a benchmark prints into
docs/measured/<name>.md, under a line saying the command, host, date and commit."""
import contextlib
import datetime
import io
import os
import platform
import subprocess
import sys
from pathlib import Path

MEASURED = Path(__file__).resolve().parents[1] / "docs" / "measured"


def provenance():
    """One line: host (machine, cores), UTC date and time, and the git commit (+dirty)."""
    root = Path(__file__).resolve().parents[1]
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, capture_output=True,
                                text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root,
                               capture_output=True, text=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        commit, dirty = "unknown", ""
    return (f"host {platform.node()} ({platform.machine()}, {os.cpu_count()} cores), "
            f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, commit "
            f"{commit}{'+dirty' if dirty else ''}, load average {os.getloadavg()[0]:.2f}")


class _Tee(io.TextIOBase):
    def __init__(self, *streams):
        self.streams = streams

    def write(self, text):
        for stream in self.streams:
            stream.write(text)
        return len(text)


@contextlib.contextmanager
def recorded(name):
    """Print as usual, and on success write everything printed to docs/measured/<name>.md."""
    captured = io.StringIO()
    with contextlib.redirect_stdout(_Tee(sys.stdout, captured)):
        yield
    MEASURED.mkdir(parents=True, exist_ok=True)
    script = Path(sys.argv[0]).resolve()
    root = MEASURED.parents[1]
    shown = script.relative_to(root) if script.is_relative_to(root) else script
    command = " ".join(["python", str(shown), *sys.argv[1:]])  # as run from the repository's root
    (MEASURED / f"{name}.md").write_text(
        f"# {name}\n\nWritten by `{command}`: {provenance()}.\n\n```\n{captured.getvalue()}```\n")
