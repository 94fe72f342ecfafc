"""The consistent Laplacian against Brookshaw and the five-point FD on the plate (issue 13).

Run:  python benchmarks/consistent.py [--quick] [--tiny --out-dir FOLDER]
For n = 21, 41, 81, 161 (--quick: 21, 41; --tiny: 11, 21 to t = 1 s, one repeat, the cost at 11),
h/dx = 1.28, with and without ghosts, on the lattice and with jitter 0.2 (seed 1): the centre and
max |error| at t = 8 s (percent of Ti) of the consistent and the Brookshaw Laplacian and the
five-point FD on the same lattices, all with RK4 at dt = 0.001 s
(inside every limit here; forward Euler's own time error at that step, about 0.005 % of Ti at the
centre, would hide the spatial error of the consistent Laplacian and the FD from n = 81 on); the
observed orders log2(e(n) / e(2n - 1)); build time, time per step and the fast product's split
(stencil rows, correction rows) and the stability analysis of both Laplacians at n = 41 and 161. Writes
docs/measured/consistent.md (or into --out-dir) with host, date and commit.
"""
import argparse
import os

import numpy as np

from sphstudy import Case
from sphstudy.methods import stability
from sphstudy.stepping.integrators import integrate, warm_up
from sphstudy.common.provenance import git_commit, run_metadata
from sphstudy.running.fixed_problem import build
from sphstudy.running.solver import solve
import record  # the sibling benchmarks (this folder is on sys.path when run)
from stepping import best_of

LAYOUTS = [(False, 0.0), (True, 0.0), (False, 0.2), (True, 0.2)]  # (ghost, jitter)
TINY_TIME = {"t_end": 1.0, "times": (1.0,)}  # a tiny run's cases stop at 1 s


def sph_case(n, laplacian, ghost, jitter, tiny=False):
    return Case(n=n, h_over_dx=1.28, ghost=ghost, laplacian=laplacian, jitter=jitter,
                seed=1 if jitter else 0, integrator="rk4", dt=0.001, **TINY_TIME if tiny else {})


def errors(case):
    """(centre, max |error|) at t = 8 s in percent of Ti, and the run's record."""
    data = solve(case)
    return data.data_vars["centre_error"][1][-1], data.data_vars["max_abs_error"][1][-1], data.attrs


def orders(values):
    """log2 of successive error ratios."""
    v = np.abs(np.array(values))
    return np.log2(v[:-1] / v[1:])


def fmt_orders(values):
    return ", ".join(f"{o:.2f}" for o in orders(values))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="n = 21, 41 only")
    record.add_options(parser)
    args = record.parse(parser, argv)
    sizes = (11, 21) if args.tiny else (21, 41) if args.quick else (21, 41, 81, 161)
    repeats, costed = (1, sizes[:1]) if args.tiny else (3, [s for s in (41, 161) if s in sizes])
    lines = ["# The consistent Laplacian: measured", "",
             "Written by `python benchmarks/consistent.py`; see [../consistent.md](../consistent.md).", ""]
    meta = run_metadata()
    lines += [f"host {meta['host_machine']}, {os.cpu_count()} cores (shared VM), {meta['date_created']}, "
              f"commit {git_commit()}", "",
              "Plate 10 x 10 cm, h/dx = 1.28 (cubic spline), RK4 dt = 0.001 s, t = 8 s; "
              "errors in percent of Ti (centre signed, max over interior particles).", ""]
    fd = {}
    for n in sizes:
        fd[n] = errors(Case(n=n, method="fd", ghost=False, integrator="rk4", dt=0.001,
                            **TINY_TIME if args.tiny else {}))[:2]
    records = {}
    for laplacian in ("consistent", "brookshaw"):
        lines += [f"## {laplacian}", "",
                  "| ghosts | jitter | " + " | ".join(f"n = {n} centre / max" for n in sizes)
                  + " | order centre | order max |",
                  "|---|---|" + "---|" * len(sizes) + "---|---|"]
        for ghost, jitter in LAYOUTS:
            rows = [errors(sph_case(n, laplacian, ghost, jitter, args.tiny)) for n in sizes]
            for n, row in zip(sizes, rows):
                records[laplacian, ghost, jitter, n] = row
            centre, worst = [r[0] for r in rows], [r[1] for r in rows]
            cells = " | ".join(f"{c:+.4f} / {m:.4f}" for c, m in zip(centre, worst))
            lines.append(f"| {'yes' if ghost else 'no'} | {jitter:g} | {cells} | {fmt_orders(centre)} "
                         f"| {fmt_orders(worst)} |")
        lines.append("")
    lines += ["## five-point FD (same lattices)", "",
              "| | " + " | ".join(f"n = {n}" for n in sizes) + " | order |",
              "|---|" + "---|" * len(sizes) + "---|",
              "| centre | " + " | ".join(f"{fd[n][0]:+.4f}" for n in sizes)
              + f" | {fmt_orders([fd[n][0] for n in sizes])} |",
              "| max | " + " | ".join(f"{fd[n][1]:.4f}" for n in sizes)
              + f" | {fmt_orders([fd[n][1] for n in sizes])} |",
              "| consistent max / FD max (ghosts, lattice) | "
              + " | ".join(f"{records['consistent', True, 0.0, n][1] / fd[n][1]:.2f}" for n in sizes)
              + " | |",
              "| consistent max / FD max (no ghosts, lattice) | "
              + " | ".join(f"{records['consistent', False, 0.0, n][1] / fd[n][1]:.2f}" for n in sizes)
              + " | |", ""]
    lines += ["## cost (h/dx = 1.28)", "",
              "Best of three (the VM's two cores are shared): build (lattice, ghosts, operator, "
              "fast-product plan), the stability analysis, and one forward-Euler step.", "",
              "| laplacian | ghosts | jitter | n | build s | stability s | Euler step us | stencil rows "
              "| correction rows | nonzeros | Euler limit s |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for n in costed:
        for ghost, jitter in LAYOUTS:
            for laplacian in ("brookshaw", "consistent"):
                case = sph_case(n, laplacian, ghost, jitter, args.tiny)
                lat, _, op, _ = build(case)
                build_seconds = best_of(repeats, lambda: build(case))
                analyse_seconds = best_of(repeats, lambda: stability.analyse(op, lat, case))
                u0, steps = np.full(op.A.shape[0], 100.0), (2_000 if args.tiny else 200_000) // n
                warm_up("euler", op, u0, case.dt)
                step = best_of(repeats, lambda: integrate("euler", op, u0, case.dt, [steps])) / steps
                first, last, rows = op.parts.first, op.parts.last, op.parts.rows
                lines.append(
                    f"| {laplacian} | {'yes' if ghost else 'no'} | {jitter:g} | {n} "
                    f"| {build_seconds:.3f} | {analyse_seconds:.2f} | {1e6 * step:.1f} | {last - first} "
                    f"| {rows.size} | {op.A.nnz} "
                    f"| {records[laplacian, ghost, jitter, n][2]['dt_limit_euler']:.5g} |")
    lines.append("")
    args.out_dir.mkdir(parents=True, exist_ok=True)
    (args.out_dir / "consistent.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
