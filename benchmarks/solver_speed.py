"""Solver speed: ours vs a scipy.sparse CSR loop in one process; writes docs/measured/solver_speed.md.

Run:  python benchmarks/solver_speed.py [--n 41] [--steps 8000] [--tiny --out-dir FOLDER]
Prints: solve time of our Euler stepping and of the same stepping with scipy's CSR product
(u = u + dt (A @ u + b)), their ratio, the operator's build time and particle-neighbour
interactions per second. --tiny: n = 11, 100 steps, one repeat.
"""
import argparse
import os
import platform
import sys

import numba
import numpy as np

import sphstudy
from sphstudy.stepping.integrators import integrate, warm_up
from sphstudy.running.fixed_problem import build
import record  # sibling modules (this folder is on sys.path when run)
from stepping import best_of


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=41)
    p.add_argument("--steps", type=int, default=8000)
    p.add_argument("--repeats", type=int, default=3)
    record.add_options(p)
    args = record.parse(p, argv)
    if args.tiny:
        args.n, args.steps, args.repeats = 11, 100, 1
    with record.recorded("solver_speed", args.out_dir, __file__, argv):
        measure(args)


def measure(args):
    """Print the comparison for the parsed arguments."""
    numba.set_num_threads(1)
    dt = 0.001
    case = sphstudy.Case(n=args.n, t_end=args.steps * dt)
    lat, ghosts, op, build_seconds = build(case)
    u0 = np.full(op.A.shape[0], case.Ti)
    warm_up("euler", op, u0, dt)
    ours = best_of(args.repeats, lambda: integrate("euler", op, u0, dt, [args.steps]))

    def scipy_loop():
        u = u0.copy()
        for _ in range(args.steps):
            u = u + dt * (op.A @ u + op.b)
        return u

    baseline = best_of(args.repeats, scipy_loop)
    difference = np.abs(scipy_loop() - integrate("euler", op, u0, dt, [args.steps]).states[-1]).max()
    build_best = best_of(args.repeats, lambda: build(case))


    interactions = op.A.nnz * args.steps
    print(f"machine: {platform.node()} {platform.machine()} {platform.processor() or ''}, "
          f"{os.cpu_count()} cores, Python {platform.python_version()}, numba single thread")
    print(f"case: n = {args.n} ({op.A.shape[0]} interior particles, {op.A.nnz} nonzeros = "
          f"particle-neighbour pairs incl. self), {args.steps} Euler steps")
    print(f"ours (stencil + CSR, numba):  {ours:.4f} s")
    print(f"scipy.sparse CSR loop:        {baseline:.4f} s   ratio ours/scipy = {ours / baseline:.3f}"
          f" (max |difference| {difference:.2e} degC)")
    print(f"operator build (search + assembly + split): {build_best:.4f} s")
    print(f"interactions per second: ours {interactions / ours:.3g}, scipy {interactions / baseline:.3g}")
    corrections = op.parts.data.size
    print(f"bytes moved per product (ours, lower bound): {24 * op.A.shape[0] + 12 * corrections:.3g} "
          f"(u, b, f once each + {corrections} correction nonzeros); flops per step {2 * op.A.nnz:.3g}")


if __name__ == "__main__":
    sys.exit(main())
