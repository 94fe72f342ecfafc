"""What numba compiles for a case on an empty cache, and for how long; writes
docs/measured/compile_cost.md.

Run:  python benchmarks/compile_cost.py [--tiny --out-dir FOLDER]

Each case runs as `sphstudy run` in a fresh process twice: on an empty NUMBA_CACHE_DIR (cold),
listening to numba's "numba:compile" events, then on the cache that run filled (warm). A compile
event nests the compiles of what the function calls; a function's seconds here are its own, plus
those of the numba internals (numpy and string implementations) it pulled in, but not those of
the package's functions it calls, so the rows add up to the whole compile.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import record  # the sibling module (this folder is on sys.path when run)

ROOT = Path(__file__).resolve().parents[1]
# The default study's case kind (a plate, Euler), then a Couette and a cellular case (params/couette.yaml,
# docs/cellular.md); --tiny: the plate at n = 11 only.
CASES = {"plate n = 41, Euler": ["--n", "41"],
         "couette n = 21, RK4": ["--scene", "couette", "--n", "21", "--alpha", "0.001", "--t-end", "1",
                                 "--times", "0.5", "1", "--dt", "auto", "--integrator", "rk4"],
         "cellular n = 32": ["--scene", "cellular", "--n", "32", "--t-end", "2", "--times", "1", "2"]}
TINY = {"plate n = 11, Euler": ["--n", "11", "--t-end", "0.1", "--times", "0.1"]}
# Run in the child: the CLI under a listener; prints {function: [signatures, seconds]} as JSON.
LISTENED = """import json, sys, time
from collections import defaultdict
from numba.core import event
own = defaultdict(lambda: [0, 0.0])
stack = []  # [name (the package's, or None), start, seconds of nested compiles of the package]
class Compiles(event.Listener):
    def on_start(self, ev):
        f = ev.data["dispatcher"].py_func
        name = f"{f.__module__.removeprefix('sphstudy.')}.{f.__qualname__}"
        stack.append([name if f.__module__.startswith("sphstudy.") else None, time.perf_counter(), 0.0])
        if stack[-1][0]:
            own[name][0] += 1
    def on_end(self, ev):
        name, start, nested = stack.pop()
        seconds = time.perf_counter() - start
        owner = next((frame for frame in reversed(stack) if frame[0]), None)
        if name:
            own[name][1] += seconds - nested
        if owner and name:
            owner[2] += seconds
        elif not stack and not name:
            own["(numba internals outside the package)"][1] += seconds
event.register("numba:compile", Compiles())
from sphstudy.cli import main
main(sys.argv[1:])
print(json.dumps(own))
"""


def run(args, cache, listen):
    """(wall seconds, {function: [signatures, seconds]} or None) of one `sphstudy run` process."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), "PYTHONPATH": str(ROOT / "src")}
    command = [sys.executable, "-c", LISTENED, "run", *args] if listen else \
        [sys.executable, "-m", "sphstudy", "run", *args]
    start = time.perf_counter()
    result = subprocess.run(command, env=env, capture_output=True, text=True)
    seconds = time.perf_counter() - start
    if result.returncode:
        raise RuntimeError(f"{' '.join(command[:2])} run {' '.join(args)} failed:\n{result.stderr[-2000:]}")
    return seconds, json.loads(result.stdout.splitlines()[-1]) if listen else None


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    record.add_options(parser)
    args = record.parse(parser, argv)
    with tempfile.TemporaryDirectory(prefix="sphstudy-compile-") as scratch, \
            record.recorded("compile_cost", args.out_dir, __file__, argv):
        for k, (title, case) in enumerate((TINY if args.tiny else CASES).items()):
            case = [*case, "-q", "-o", str(Path(scratch, f"case{k}.nc"))]
            cache = Path(scratch, f"cache{k}")
            cold, functions = run(case, cache, listen=True)
            warm = run(case, cache, listen=False)[0]
            total = sum(seconds for _, seconds in functions.values())
            print(f"{title}: `sphstudy run {' '.join(case[:-3])}`: cold {cold:.1f} s, warm {warm:.1f} s, "
                  f"compiling {total:.1f} s")
            print("| function | signatures | compile seconds |")
            print("|---|---|---|")
            for name, (signatures, seconds) in sorted(functions.items(), key=lambda item: -item[1][1]):
                print(f"| {name} | {signatures or ''} | {seconds:.2f} |")
            print()


if __name__ == "__main__":
    main()
