"""Heat carried by Couette flow: Lagrangian SPH against the grid schemes, measured side by side.

Run:  python benchmarks/couette.py [--quick] [--tiny --out-dir FOLDER]
Solves, one after another in this process (so their times compare), the cases of
params/couette.yaml (--quick: n <= 81; --tiny: those of its smallest n, run at n = 21 to t = 0.5 s,
and a fifth of the scan so), the consistent Laplacian's and Brookshaw's at n = 241 for
the convergence orders at Pe = 10 and 100, and the h/dx scan of params/couette_h.yaml; writes
docs/measured/couette.md with host, date and commit. Errors: max |T - T_exact| over the evolving
particles at strain 3, in percent of the Gaussian's amplitude (Ti - Tb).
"""
import argparse
import math
from pathlib import Path


import record  # the sibling module (this folder is on sys.path when run)
from sphstudy.study.configs import load_study
from sphstudy.study.analysis import scheme_label
from sphstudy.scenes import SCENES
from sphstudy.running.solver import RunFailure, solve

PARAMS = Path(__file__).resolve().parents[1] / "params"
# The extra resolution of the convergence orders, and the Pe at which they are taken.
FINEST = 241
ORDER_ALPHAS = (0.1, 0.01)
TINY = {"n": 21, "t_end": 0.5, "times": (0.5,)}  # what a tiny run changes in a case


def tiny_cases(cases, every=1):
    """A tiny run's cases: those of the smallest n (every ``every``-th), changed by ``TINY``."""
    smallest = min(c.n for c in cases)
    return [c.replace(**TINY) for c in cases if c.n == smallest][::every]


def warm_up(cases):
    """Solve a small case of each kind (scheme, integrator, h/dx) first: numba compiles (or loads)
    its loops and the frozen operators' limits are computed once, so no case's time includes them."""
    kinds = {(c.method, c.laplacian, c.advection, c.integrator, c.h_over_dx, c.ghost): c for c in cases}
    for case in kinds.values():
        solve(case.replace(n=21))


def measure(case):
    """One row: the case's scheme, n, Pe, h/dx, max |error| at t_end (%), seconds, steps."""
    try:
        data = solve(case)
    except RunFailure as failure:
        return {"scheme": scheme_label(case), "n": case.n, "failed": str(failure)}
    a = data.attrs
    return {"scheme": scheme_label(case), "n": case.n, "pe": SCENES[case.scene].peclet(case),
            "h_over_dx": case.h_over_dx,
            "error": float(data.data_vars["max_abs_error"][1][-1]), "case_seconds": a["case_seconds"],
            "solve_seconds": a["solve_seconds"], "steps": a["n_steps"]}


def pe_text(pe):
    return "0" if pe == 0 else f"{pe:g}"


def error_table(rows):
    """Max |error| (%) per scheme and n (rows) and Pe (columns)."""
    pes = sorted({r["pe"] for r in rows})
    print("| scheme | n | " + " | ".join(f"Pe {pe_text(pe)}" for pe in pes) + " |")
    print("|---|---|" + "---|" * len(pes))
    for scheme in sorted({r["scheme"] for r in rows}):
        for n in sorted({r["n"] for r in rows if r["scheme"] == scheme}):
            found = {r["pe"]: r["error"] for r in rows if r["scheme"] == scheme and r["n"] == n}
            print(f"| {scheme} | {n} | " + " | ".join(f"{found[pe]:.3g}" if pe in found else "-"
                                                    for pe in pes) + " |")


def cost_table(rows):
    """Whole-case seconds per scheme and n at Pe 1000 (the default), and the steps taken."""
    print("| scheme | n | case seconds | solve seconds | steps |")
    print("|---|---|---|---|---|")
    for r in sorted(rows, key=lambda r: (r["scheme"], r["n"])):
        if r["pe"] == 1000:
            print(f"| {r['scheme']} | {r['n']} | {r['case_seconds']:.3f} | {r['solve_seconds']:.3f} | "
                  f"{r['steps']} |")


def sph_scaling(rows):
    """SPH's error times Pe for Pe >= 1000: constant if its error is the diffusion's alone."""
    print("| scheme | n | error x Pe at Pe 1000 | at Pe 1e4 | ratio |")
    print("|---|---|---|---|---|")
    for scheme in sorted({r["scheme"] for r in rows if r["scheme"].startswith("SPH")}):
        for n in sorted({r["n"] for r in rows if r["scheme"] == scheme}):
            found = {r["pe"]: r["error"] * r["pe"] for r in rows if r["scheme"] == scheme and r["n"] == n}
            if 1000 in found and 1e4 in found:
                print(f"| {scheme} | {n} | {found[1000]:.3g} | {found[1e4]:.3g} | "
                      f"{found[1e4] / found[1000]:.3f} |")


def crossover(rows):
    """Per grid scheme and n, the smallest Pe from which each SPH Laplacian is more accurate at the
    same n (and stays so at every larger Pe), and at equal cost: from which Pe some SPH case costs
    no more than the grid case and is more accurate."""
    flowing = [r for r in rows if r["pe"] > 0]
    sph = sorted({r["scheme"] for r in flowing if r["scheme"].startswith("SPH")})
    grids = sorted({r["scheme"] for r in flowing if r["scheme"].startswith("grid")})
    print("| grid scheme | n | " + " | ".join(f"{s}: from Pe (equal n) | {s}: from Pe (equal cost)"
                                             for s in sph) + " |")
    print("|---|---|" + "---|---|" * len(sph))
    for grid in grids:
        for n in sorted({r["n"] for r in flowing if r["scheme"] == grid}):
            cells = []
            for scheme in sph:
                at_n, at_cost = [], []
                for g in sorted((r for r in flowing if r["scheme"] == grid and r["n"] == n),
                                key=lambda r: r["pe"]):
                    same = [r for r in flowing if r["scheme"] == scheme and r["n"] == n and r["pe"] == g["pe"]]
                    cheap = [r for r in flowing if r["scheme"] == scheme and r["pe"] == g["pe"]
                             and r["case_seconds"] <= g["case_seconds"]]
                    at_n.append((g["pe"], bool(same) and same[0]["error"] < g["error"]))
                    at_cost.append((g["pe"], any(r["error"] < g["error"] for r in cheap)))
                cells += [_from(at_n), _from(at_cost)]
            print(f"| {grid} | {n} | " + " | ".join(cells) + " |")


def _from(wins):
    """The smallest Pe from which every larger Pe is a win, as text ('never' if the last is not)."""
    first = None
    for pe, win in wins:
        first = (pe if first is None else first) if win else None
    return "never" if first is None else pe_text(first)


def orders(rows):
    """Observed order log(e(n1) / e(n2)) / log(dx1 / dx2) between successive n, per scheme and Pe."""
    print("| scheme | Pe | n pair | order |")
    print("|---|---|---|---|")
    for scheme in sorted({r["scheme"] for r in rows}):
        for pe in sorted({r["pe"] for r in rows if r["scheme"] == scheme}):
            found = sorted((r["n"], r["error"]) for r in rows if r["scheme"] == scheme and r["pe"] == pe)
            for (n1, e1), (n2, e2) in zip(found, found[1:]):
                order = math.log(e1 / e2) / math.log((n2 - 1) / (n1 - 1))
                print(f"| {scheme} | {pe_text(pe)} | {n1} -> {n2} | {order:.2f} |")


def h_scan(rows):
    """Per n: the scanned h/dx of the smallest max |error| (at an end of the scan it is no optimum:
    said so), and the errors at 1.25, the fixed plate's optimum, and at 1.0."""
    print("| n | h/dx scanned | smallest max error (%) at h/dx | at h/dx 1.25 | at 1.0 |")
    print("|---|---|---|---|---|")
    for n in sorted({r["n"] for r in rows}):
        found = sorted((r["h_over_dx"], r["error"]) for r in rows if r["n"] == n)
        best = min(found, key=lambda item: item[1])
        end = " (the scan's end)" if best[0] in (found[0][0], found[-1][0]) else ""
        at = dict(found)
        print(f"| {n} | {found[0][0]:g} - {found[-1][0]:g} | {best[1]:.3g} at {best[0]:g}{end} | "
              f"{at.get(1.25, math.nan):.3g} | {at.get(1.0, math.nan):.3g} |")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="only n <= 81")
    record.add_options(parser)
    args = record.parse(parser, argv)
    study = load_study(PARAMS / "couette.yaml")
    cases = [c for c in study.cases if not args.quick or c.n <= 81]
    if args.tiny:
        cases = tiny_cases(cases)
    elif not args.quick:
        template = next(c for c in cases if c.method == "sph" and c.laplacian == "consistent")
        cases += [template.replace(n=FINEST, alpha=alpha, laplacian=laplacian)
                  for laplacian in ("consistent", "brookshaw") for alpha in ORDER_ALPHAS]
    warm_up(cases)
    rows = [measure(case) for case in cases]
    failed = [r for r in rows if "failed" in r]
    rows = [r for r in rows if "failed" not in r]
    scanned = [c for c in load_study(PARAMS / "couette_h.yaml").cases if not args.quick or c.n <= 41]
    if args.tiny:
        scanned = tiny_cases(scanned, every=5)
    warm_up(scanned)
    scan = [measure(c) for c in scanned]
    with record.recorded("couette" + ("_quick" if args.quick else ""), args.out_dir, __file__, argv):
        print("## Max |error| at strain 3 (% of the amplitude)\n")
        error_table(rows)
        print("\n## SPH's error times Pe (constant: no advection error)\n")
        sph_scaling(rows)
        print("\n## From which Pe SPH is more accurate than each grid scheme\n")
        crossover(rows)
        print("\n## Observed orders in dx\n")
        orders(rows)
        print("\n## Cost at Pe 1000 (one process, one case after another)\n")
        cost_table(rows)
        print("\n## Brookshaw over h/dx at Pe 1000 (params/couette_h.yaml)\n")
        h_scan([r for r in scan if "failed" not in r])
        for r in failed:
            print(f"\nfailed: {r['scheme']} n = {r['n']}: {r['failed']}")


if __name__ == "__main__":
    main()
