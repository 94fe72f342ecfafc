"""One numba thread or two, on a quiet machine and on one whose cores are shared.

Run:  python benchmarks/threads.py [--sizes 161 321 641 1281] [--repeats 5] [--tiny --out-dir FOLDER]
One process. For each n (the paper's case, fast method, forward Euler at dt = 0.1 dx^2 / alpha)
the stepping runs ``--repeats`` times on one thread and on two, the two interleaved, first with
the machine as it is, then with two busy processes spinning beside it (a load of about four on
two cores, as when two batches or another user share the machine). Each run takes enough steps
for about half a second on one thread. Prints per step the median and the slowest run of each,
their ratio (two threads over one), the cost model's estimate of a step
(``cost.step_seconds``) and the threads the rule gives the case on two cores
(``cost.threads_for``), and writes it all to docs/measured/threads.md. --tiny: n = 21, one repeat
of runs of about 10 ms.
"""
import argparse
import multiprocessing
import statistics
import sys
import time

import numba
import numpy as np

import sphstudy
import record
from sphstudy.cases.cost import THREADED_STEP_SECONDS, step_seconds, threads_for
from sphstudy.stepping.integrators import integrate, warm_up
from sphstudy.running.fixed_problem import build

RUN_SECONDS = 0.5  # about this long on one thread per timed run
TINY_RUN_SECONDS = 0.01  # and in a tiny run


def _spin():
    while True:
        pass


def timed_runs(op, u0, dt, steps, repeats):
    """{threads: [seconds per step of each run]}, one and two threads taking turns."""
    times = {1: [], 2: []}
    for _ in range(repeats):
        for threads in times:
            numba.set_num_threads(threads)
            start = time.perf_counter()
            integrate("euler", op, u0, dt, [steps])
            times[threads].append((time.perf_counter() - start) / steps)
    numba.set_num_threads(1)
    return times


def measure(n, repeats, load, run_seconds=RUN_SECONDS):
    """One row: the step times of case n with ``load`` busy processes beside, each run about
    ``run_seconds`` long on one thread."""
    case = sphstudy.Case(n=n)
    op = build(case)[2]
    dt = 0.1 * case.dx**2 / case.alpha
    u0 = np.full(op.A.shape[0], case.Ti)
    warm_up("euler", op, u0, dt)
    start = time.perf_counter()
    integrate("euler", op, u0, dt, [10])
    steps = max(10, int(run_seconds / ((time.perf_counter() - start) / 10)))
    hogs = [multiprocessing.Process(target=_spin, daemon=True) for _ in range(load)]
    for hog in hogs:
        hog.start()
    try:
        times = timed_runs(op, u0, dt, steps, repeats)
    finally:
        for hog in hogs:
            hog.terminate()
            hog.join()
    return {"n": n, "N": op.A.shape[0], "steps": steps, "estimate": step_seconds(case),
            "rule": threads_for(case, 2), **{f"{k}_{stat.__name__}": stat(v) * 1e6
                                              for k, v in times.items() for stat in (statistics.median, max)}}


def report(rows, load):
    print(f"\n{'busy processes beside: ' + str(load) if load else 'the machine as it is'}:\n")
    print("| n | N | steps a run | estimate (us/step) | rule, 2 cores | 1 thread median | 1 thread "
          "slowest | 2 threads median | 2 threads slowest | 2 / 1 median | 2 / 1 slowest |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['n']} | {r['N']} | {r['steps']} | {r['estimate'] * 1e6:.0f} | {r['rule']} | "
              f"{r['1_median']:.0f} | {r['1_max']:.0f} | {r['2_median']:.0f} | {r['2_max']:.0f} | "
              f"{r['2_median'] / r['1_median']:.2f} | {r['2_max'] / r['1_max']:.2f} |")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[161, 321, 641, 1281])
    parser.add_argument("--repeats", type=int, default=5)
    record.add_options(parser)
    args = record.parse(parser, argv)
    if args.tiny:
        args.sizes, args.repeats = [21], 1
    run_seconds = TINY_RUN_SECONDS if args.tiny else RUN_SECONDS
    with record.recorded("threads", args.out_dir, __file__, argv):
        print(f"Microseconds per forward-Euler step, median and slowest of {args.repeats} runs of "
              f"each; the rule gives a case two threads from an estimated "
              f"{THREADED_STEP_SECONDS * 1e3:g} ms a step on (`cost.THREADED_STEP_SECONDS`).")
        for load in (0, 2):
            report([measure(n, args.repeats, load, run_seconds) for n in args.sizes], load)


if __name__ == "__main__":
    sys.exit(main())
