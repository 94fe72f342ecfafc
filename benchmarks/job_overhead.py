"""Per-job overhead of a study job (issue 5): what a `sphstudy run` process costs beyond its case.

Run:  python benchmarks/job_overhead.py [--n 41] [--repeats 5]
One run measures, each the median of --repeats fresh processes of this interpreter, with the thread
variables Snakemake gives a one-thread job:
  job        the wall time of `python -m sphstudy run --n N -q -o <file>`, as the Snakefile runs it,
             alone and handed to a warm server (sphstudy.server), the two alternating
  start      the wall time of `python -c pass` (interpreter start and exit)
  stages     inside one process: the imports (numpy, numba, scipy, netCDF4, sphstudy), the first
             case (its extra over a warm case is numba's start-up and cache load), the file write
  work       the same case solved again in that warm process: the part that is not overhead
and prints overhead = job - work for both kinds of job, with the stages that make up a lone job's.
"""
import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time

from sphstudy import server

# Timed in a fresh process: each import on its own, then the case cold, its write, and warm.
STAGES = """
import json, sys, time
marks = [("start", time.perf_counter())]
def mark(name):
    marks.append((name, time.perf_counter()))
import numpy; mark("import numpy")
import numba; mark("import numba")
import scipy.sparse; mark("import scipy.sparse")
import netCDF4; mark("import netCDF4")
import sphstudy.cli; mark("import sphstudy")
from sphstudy import Case, solve, write_case
case = Case(n=int(sys.argv[1]))
data = solve(case); mark("first case")
write_case(data, sys.argv[2]); mark("write")
solve(case); mark("warm case")
print(json.dumps({name: t - marks[k][1] for k, (name, t) in enumerate(marks[1:])}))
"""


def wall_seconds(command, env):
    """Wall time (s) of one run of ``command``."""
    start = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True, env=env)
    return time.perf_counter() - start


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=41)
    p.add_argument("--repeats", type=int, default=5)
    args = p.parse_args()
    # As Snakemake runs a job of the case rule (threads: 1), and as the server is started for them.
    env = dict(os.environ, **server.thread_variables(1))
    env.pop(server.ENV, None)
    with tempfile.TemporaryDirectory() as folder:
        out = os.path.join(folder, "case.nc")
        job_command = [sys.executable, "-m", "sphstudy", "run", "--n", str(args.n), "-q", "-o", out]
        subprocess.run(job_command, check=True, env=env)  # fills numba's cache
        server.start(os.path.join(folder, "server.log"))
        served_env = dict(env, **{server.ENV: os.environ[server.ENV]})
        subprocess.run(job_command, check=True, env=served_env)  # waits until the server is warm
        alone, served = [], []
        for _ in range(args.repeats):
            alone.append(wall_seconds(job_command, env))
            served.append(wall_seconds(job_command, served_env))
        server.stop()
        start = statistics.median(wall_seconds([sys.executable, "-c", "pass"], env)
                                  for _ in range(args.repeats))
        runs = [json.loads(subprocess.run([sys.executable, "-c", STAGES, str(args.n), out], check=True,
                                          capture_output=True, text=True, env=env).stdout)
                for _ in range(args.repeats)]
    job, job_served = statistics.median(alone), statistics.median(served)
    stages = {name: statistics.median(run[name] for run in runs) for name in runs[0]}
    work = stages.pop("warm case")
    stages["first case"] -= work
    print(f"machine: {platform.node()} {platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}, load average {os.getloadavg()[0]:.2f}; n = {args.n}, "
          f"medians of {args.repeats} processes")
    print(f"job (`python -m sphstudy run`)  {job:.3f} s alone, {job_served:.3f} s served "
          f"(ratio {job_served / job:.2f})")
    print(f"work (the case, warm process)   {work:.3f} s")
    print(f"overhead of a served job        {job_served - work:.3f} s")
    print(f"overhead of a job alone         {job - work:.3f} s, made of:")
    print(f"  interpreter start and exit    {start:.3f} s")
    for name, seconds in stages.items():
        label = "numba start-up + cache load" if name == "first case" else name
        print(f"  {label:<30}{seconds:.3f} s")
    print(f"  rest (arguments, exit)        {job - work - start - sum(stages.values()):.3f} s")


if __name__ == "__main__":
    sys.exit(main())
