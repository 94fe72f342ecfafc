"""How long a developer waits for the quick test tier (docs/layout.md, "Tests and benchmarks"): its
wall time on both cores (pytest-xdist, ``-n 2``) and in one process, side by side, after a run that
fills numba's cache; writes docs/measured/test_tiers.md.

Run:  python benchmarks/test_tiers.py [--repeats K]

Each command runs K times in turn (default 3; the table gives the fastest and every run, and the
load average), from the checkout's root in this interpreter. ``--tiny`` times one small test file.
"""
import argparse
import os
import re
import subprocess
import sys
import time
from pathlib import Path

from record import add_options, parse, recorded  # the sibling module (this folder is on sys.path when run)

ROOT = Path(__file__).resolve().parents[1]
QUICK = ["-m", "not slow and not process"]
TINY = ["tests/test_kernels.py"]


# A developer's default: pytest keeps its rewritten test modules as bytecode, which
# PYTHONDONTWRITEBYTECODE (set on some machines, this one included) forbids: every collection
# would rewrite all of them again.
ENVIRONMENT = {name: value for name, value in os.environ.items() if name != "PYTHONDONTWRITEBYTECODE"}


def timed(arguments):
    """(wall seconds, pytest's last line) of ``python -m pytest -q arguments``, which must pass."""
    command = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *arguments]
    start = time.perf_counter()
    result = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, env=ENVIRONMENT)
    seconds = time.perf_counter() - start
    last = (result.stdout.strip().splitlines() or [""])[-1]
    if result.returncode:
        raise RuntimeError(f"{' '.join(command)} failed: {last}\n{result.stdout[-2000:]}")
    return seconds, re.sub(r" in [\d.]+s.*", "", last.strip("= "))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="runs of each command (default 3)")
    add_options(parser)
    args = parse(parser, argv)
    selection = TINY if args.tiny else QUICK
    repeats = 1 if args.tiny else args.repeats
    commands = {"both cores (`-n 2`)": [*selection, "-n", "2"], "one process": selection}
    loads = [os.getloadavg()[0]]
    timed(commands["one process"])  # fills numba's cache and the bytecode: not the tier's time
    runs = {label: [] for label in commands}
    for _ in range(repeats):
        for label, arguments in commands.items():
            seconds, outcome = timed(arguments)
            runs[label].append(seconds)
    loads.append(os.getloadavg()[0])
    with recorded("test_tiers", args.out_dir, __file__, argv):
        print(f"The quick tier, `python -m pytest {' '.join(repr(a) if ' ' in a else a for a in selection)}`, "
              f"{outcome}; each command {repeats} time(s) in turn after a run that filled numba's cache "
              "and pytest's bytecode (PYTHONDONTWRITEBYTECODE unset); "
              f"load average {loads[0]:.1f} before, {loads[1]:.1f} after.\n")
        print("| how | fastest wall | every run |")
        print("|---|---|---|")
        for label, seconds in runs.items():
            print(f"| {label} | {min(seconds):.1f} s | {', '.join(f'{s:.1f}' for s in seconds)} s |")
        print(f"\nBoth cores take {min(runs['both cores (`-n 2`)']) / min(runs['one process']):.2f} of one "
              "process's fastest wall.")


if __name__ == "__main__":
    main()
