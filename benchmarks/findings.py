"""The numbers of README's "What it finds" that no other benchmark writes, each to its own table.

Run:  python benchmarks/findings.py [--only lattice_factor optimum fd_vs_sph kernels varying_h_untuned]
                                    [--jobs 2] [--tiny --out-dir FOLDER]

Every table is computed here from real runs (``sphstudy.running.solver.solve``) or from the lattice
factor formula (``sphstudy.study.lattice_factor``), and written to docs/measured/<name>.md under a line naming
the command, host, date, commit and load (``record.provenance``):

- ``lattice_factor``: S(h/dx) of every kernel at the default study's h/dx, and where S crosses 1
  (a 0.01 scan from the kernel's smallest h/dx to 2, each crossing refined by Brent's root finder).
  A formula: well under a second.
- ``optimum``: the default study (params/study.yaml, Euler, dt = 1 ms, t = 8 s): centre and max
  error at t = 8 s of all 78 cases, the grid optimum (smallest |centre error|) per n and ghost
  setting, and every bracket refined on real runs to 1e-4 in h/dx (``sphstudy.study.refine_optimum``): each
  zero crossing of the centre error, and the max-error minimum between the grid minimum's
  neighbours and inside every interval where the centre error changes sign (as
  benchmarks/varying_h.py does). About a minute on two cores.
- ``fd_vs_sph``: the cases of params/speed.yaml (SPH h/dx = 1.28 with ghosts, five-point FD;
  Euler at dt = 1 ms and Crank-Nicolson at dt: accurate): max error at t = 8 s, fastest of three
  solve times, and FD against SPH at each n. About half a minute.
- ``kernels``: n = 41, RK4 at dt = 1 ms: the cubic spline with Brookshaw's Laplacian and ghosts
  (its crossing near 1.25 and max-error minimum refined), the cubic spline's consistent Laplacian
  with and without ghosts, and the Wendland C2 kernel with Brookshaw's and ghosts, over the default
  study's h/dx. About half a minute.
- ``varying_h_untuned``: the distributions of params/varying_h.yaml at the untuned interior
  h/dx = 1.28 against the constant h there, n = 41 and 81, with and without ghosts. About half a
  minute.

--tiny: optimum, kernels and varying_h_untuned on one lattice of n = 11 to t = 1 s, searches to
1e-2 in h/dx; fd_vs_sph at n = 21 alone, one solve each.
"""
import argparse
import sys
import time
from functools import partial
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import record  # noqa: E402
from record import provenance  # noqa: E402

STUDY_H = [0.8, 0.9, 1.0, 1.1, 1.2, 1.25, 1.28, 1.3, 1.4, 1.5, 1.6, 1.8, 2.0]
PREAMBLE = "Errors in percent of Ti at t = 8 s (centre signed, max over the evolving particles)."
XTOL = 1e-4  # h/dx: where the searches stop
TINY_XTOL = 1e-2  # and a tiny run's
TINY_N, TINY_T_END = 11, 1.0  # a tiny run's lattice and last time (s)


def write(name, title, lines, seconds, folder, tiny):
    command = " ".join(["python", "benchmarks/findings.py", "--only", name, *(["--tiny"] if tiny else [])])
    text = "\n".join([f"# {title}", "", f"Written by `{command}`: {provenance()}; {seconds:.0f} s.", "",
                      *lines, ""])
    (folder / f"{name}.md").write_text(text)
    print(text)


def sized(case, tiny):
    """``case``, or for a tiny run the same case on the tiny lattice to the tiny run's last time."""
    return case.replace(n=TINY_N, t_end=TINY_T_END, times=(TINY_T_END,)) if tiny else case


def final(case):
    """(centre, max) at the final time of a real run (nan if refused or unstable)."""
    from sphstudy.study.refine_optimum import final_errors

    return final_errors(case)


def parallel(function, items, jobs):
    from joblib import Parallel, delayed

    return Parallel(n_jobs=jobs)(delayed(function)(item) for item in items)


def grid_lines(cases, jobs):
    """{key: (h array, centre array, max array)} for cases keyed by (key, h/dx)."""
    keys = sorted({key for key, _ in cases}, key=str)
    results = dict(zip(list(cases), parallel(final, list(cases.values()), jobs)))
    out = {}
    for key in keys:
        hs = sorted(h for k, h in cases if k == key)
        out[key] = (np.array(hs), np.array([results[(key, h)][0] for h in hs]),
                    np.array([results[(key, h)][1] for h in hs]))
    return out


def _search(task, xtol):
    from sphstudy.study.refine_optimum import max_error_minimum, zero_crossing

    key, kind, template, low, high = task
    search = zero_crossing if kind == "crossing" else max_error_minimum
    return key, search(template, low, high, xtol)


def refinements(lines, templates, jobs, xtol, minimise_in_crossings=True):
    """Every zero crossing and max-error minimum of each line, refined on real runs to ``xtol``."""
    from sphstudy.study.refine_optimum import brackets

    tasks = []
    for key, (h, centre, largest) in lines.items():
        found = brackets(h, centre, largest)
        for kind, low, high in found:
            tasks.append((key, kind, templates[key], float(low), float(high)))
            if kind == "crossing" and minimise_in_crossings:
                tasks.append((key, "minimum", templates[key], float(low), float(high)))
    rows = parallel(partial(_search, xtol=xtol), tasks, jobs)
    unique = {}
    for key, row in rows:  # the same search twice (grid minimum next to a crossing) kept once
        unique.setdefault((key, row["kind"], round(row["h_over_dx"], 4)), row)
    return unique


def at(rows):
    """'h/dx (max error), ...' of refined rows."""
    return ", ".join(f"{r['h_over_dx']:.4f} ({r['max_abs_error']:.4f})" for r in rows)


def lattice_factor(jobs, tiny):
    """A formula: the same run, tiny or not."""
    from scipy.optimize import brentq

    from sphstudy.sph.kernels import KERNELS
    from sphstudy.study.lattice_factor import lattice_factor as S

    lines = ["On a full square lattice the Brookshaw Laplacian of x^2 + y^2 is 4 S alpha instead of 4 alpha, "
             "S(h/dx) = -1/2 sum_j (r_j / h) h W'(r_j) over an infinite unit lattice "
             "(`sphstudy.study.lattice_factor`); "
             "1 in the continuum. With ghosts the SPH plate behaves like the exact plate of diffusivity "
             "S alpha (docs/method.md).", "",
             "| h/dx | " + " | ".join(KERNELS) + " |", "|---|" + "---|" * len(KERNELS)]
    for h in sorted({*STUDY_H, 1.24}):
        lines.append(f"| {h:g} | " + " | ".join(f"{S(h, k):.4f}" for k in KERNELS) + " |")
    lines += ["", "Where S = 1 (a 0.01 scan from the kernel's smallest h/dx to 2, then Brent's root "
              "finder to 1e-6):", "", "| kernel | h/dx where S crosses 1 | S at h/dx = 2 |", "|---|---|---|"]
    for name, kernel in KERNELS.items():
        start = np.ceil(100.0 / kernel.support_factor + 1e-9) / 100.0
        h = np.round(np.arange(start, 2.0 + 1e-9, 0.01), 2)
        s = np.array([S(v, name) for v in h]) - 1.0
        roots = [brentq(lambda v: S(v, name) - 1.0, h[i], h[i + 1], xtol=1e-6)
                 for i in np.flatnonzero(s[:-1] * s[1:] < 0)]
        lines.append(f"| {name} | {', '.join(f'{r:.4f}' for r in roots) or 'none below 2'} | {S(2.0, name):.4f} |")
    return "The lattice factor S(h/dx)", lines


def optimum(jobs, tiny):
    from sphstudy.study.configs import load_study

    study = load_study(str(Path(__file__).resolve().parents[1] / "params" / "study.yaml"))
    chosen = [sized(c, tiny) for c in study.cases if not tiny or c.n == study.cases[0].n]
    cases = {((c.n, c.ghost), c.h_over_dx): c for c in chosen}
    lines = grid_lines(cases, jobs)
    templates = {key: next(c for (k, _), c in cases.items() if k == key) for key in lines}
    refined = refinements(lines, templates, jobs, TINY_XTOL if tiny else XTOL)
    out = ["Default study (params/study.yaml): cubic spline, Brookshaw's Laplacian, Euler, dt = 1 ms. "
           + PREAMBLE, "", "## The grid", "",
           "| h/dx | " + " | ".join(f"n = {n}, {'ghosts' if g else 'no ghosts'}: centre / max"
                                   for n, g in lines) + " |", "|---|" + "---|" * len(lines)]
    for i, h in enumerate(STUDY_H):
        out.append(f"| {h:g} | " + " | ".join(f"{c[i]:+.4f} / {m[i]:.4f}" for _, c, m in lines.values()) + " |")
    out += ["", "## The optimum", "",
            "Grid optimum: the grid h/dx of smallest |centre error|; crossings interpolated linearly "
            "on the grid, then refined by Brent's root finder on real runs (to 1e-4 in h/dx); max-error "
            "minima by Brent's bounded minimiser between the grid minimum's neighbours and inside "
            "every interval where the centre error changes sign.", "",
            "| n | ghosts | grid optimum (centre) | grid crossings | refined crossings (max error there) "
            "| max-error minima (max error) | smallest max error |", "|---|---|---|---|---|---|---|"]
    for (n, ghost), (h, centre, largest) in lines.items():
        best = int(np.nanargmin(np.abs(centre)))
        signs = np.flatnonzero(centre[:-1] * centre[1:] < 0)
        linear = [h[i] - centre[i] * (h[i + 1] - h[i]) / (centre[i + 1] - centre[i]) for i in signs]
        rows = [r for (k, _, _), r in refined.items() if k == (n, ghost)]
        cross = sorted((r for r in rows if r["kind"] == "zero crossing"), key=lambda r: r["h_over_dx"])
        minima = sorted((r for r in rows if r["kind"] == "max error minimum"), key=lambda r: r["h_over_dx"])
        smallest = min(rows, key=lambda r: r["max_abs_error"])
        out.append(f"| {n} | {'yes' if ghost else 'no'} | {h[best]:.2f} ({centre[best]:+.4f}) | "
                   f"{', '.join(f'{v:.3f}' for v in linear)} | "
                   f"{at(cross)} | {at(minima)} | "
                   f"{smallest['max_abs_error']:.4f} at {smallest['h_over_dx']:.4f} |")
    return "The default study's optimum", out


def _timed(case, repeats):
    from sphstudy.running.solver import solve

    runs = [solve(case) for _ in range(repeats)]
    attrs = runs[0].attrs
    return (float(runs[0].data_vars["max_abs_error"][1][-1]), attrs["dt_used"],
            min(r.attrs["solve_seconds"] for r in runs))


def fd_vs_sph(jobs, tiny):
    """Its cases keep their times, tiny or not: Crank-Nicolson's dt: accurate needs them."""
    from sphstudy.study.configs import load_study

    study = load_study(str(Path(__file__).resolve().parents[1] / "params" / "speed.yaml"))
    sizes = (21,) if tiny else (21, 41, 81)
    cases = [c for c in study.cases if c.n in sizes and (c.method == "fd" or c.h_over_dx == 1.28)]
    repeats = 1 if tiny else 3
    results = parallel(partial(_timed, repeats=repeats), cases, 1)  # one at a time: the times are compared
    by = {(c.method, c.n, c.integrator): r for c, r in zip(cases, results)}
    out = ["params/speed.yaml's cases at n = 21, 41, 81: SPH (cubic spline, Brookshaw, h/dx = 1.28, ghosts) "
           "and five-point FD on the same lattice; Euler at dt = 1 ms, Crank-Nicolson at dt: accurate. "
           "Max error at t = 8 s in percent of Ti; solve: the fastest of three, seconds, one case at a time.",
           "", "| method | integrator | n | dt [s] | max error | solve [s] |", "|---|---|---|---|---|---|"]
    for (method, n, integrator), (largest, dt, seconds) in sorted(by.items()):
        out.append(f"| {method} | {integrator} | {n} | {dt:g} | {largest:.4f} | {seconds:.4f} |")
    out += ["", "SPH against FD at the same n and integrator (max error SPH / FD: how many times FD is "
            "more accurate; solve SPH / FD):", "",
            "| integrator | n | error SPH / FD | solve SPH / FD |", "|---|---|---|---|"]
    for integrator in ("crank_nicolson", "euler"):
        for n in sizes:
            sph, fd = by[("sph", n, integrator)], by[("fd", n, integrator)]
            out.append(f"| {integrator} | {n} | {sph[0] / fd[0]:.1f} | {sph[2] / fd[2]:.2f} |")
    return "Finite differences against SPH on the plate", out


def kernels(jobs, tiny):
    from sphstudy import Case

    lines_of = {("cubic_spline", "brookshaw", True), ("cubic_spline", "consistent", True),
                ("cubic_spline", "consistent", False), ("wendland_c2", "brookshaw", True)}
    cases = {(key, h): sized(Case(n=41, h_over_dx=h, kernel=key[0], laplacian=key[1],
                                  ghost=key[2], integrator="rk4", dt=0.001), tiny)
             for key in lines_of for h in STUDY_H}
    lines = grid_lines(cases, jobs)
    target = ("cubic_spline", "brookshaw", True)
    refined = refinements({target: lines[target]}, {target: cases[(target, 1.25)]}, jobs,
                          TINY_XTOL if tiny else XTOL)
    out = ["n = 41, RK4 at dt = 1 ms (its time error is far below the space error). " + PREAMBLE, "",
           "| h/dx | " + " | ".join(f"{k} {lap}, {'ghosts' if g else 'no ghosts'}: centre / max"
                                   for k, lap, g in lines) + " |", "|---|" + "---|" * len(lines)]
    for i, h in enumerate(STUDY_H):
        out.append(f"| {h:g} | " + " | ".join(f"{c[i]:+.4f} / {m[i]:.4f}" for _, c, m in lines.values()) + " |")
    out += ["", "The cubic spline with Brookshaw's Laplacian and ghosts, refined on real runs (to 1e-4 in h/dx):",
            "", "| kind | h/dx | centre | max |", "|---|---|---|---|"]
    for (_, kind, _), r in sorted(refined.items(), key=lambda item: (item[0][1], item[0][2])):
        out.append(f"| {kind} | {r['h_over_dx']:.4f} | {r['centre_error']:+.4f} | {r['max_abs_error']:.4f} |")
    out += ["", "Sign changes of the centre error on the grid: " + "; ".join(
        f"{k} {lap} {'ghosts' if g else 'no ghosts'}: "
        + (", ".join(f"{h[i]:g}-{h[i + 1]:g}" for i in np.flatnonzero(c[:-1] * c[1:] < 0)) or "none")
        for (k, lap, g), (h, c, _) in lines.items())]
    return "Kernels and Laplacians at n = 41", out


def varying_h_untuned(jobs, tiny):
    from sphstudy import Case

    sizes = (TINY_N,) if tiny else (41, 81)
    cases = [Case(n=n, h_over_dx=1.28, ghost=g, h_wall_ratio=r, h_blend=b)
             for n in sizes for g in (False, True) for r in (0.8, 0.9, 1.1, 1.25, 1.5) for b in (2.0, 4.0, 8.0)]
    cases += [Case(n=n, h_over_dx=1.28, ghost=g) for n in sizes for g in (False, True)]
    cases = [sized(c, tiny) for c in cases]
    results = parallel(final, cases, jobs)
    out = ["params/varying_h.yaml's distributions (h_wall_ratio / h_blend in dx) at the interior h/dx = 1.28, "
           "untuned, against the constant h at 1.28; Euler, dt = 1 ms. " + PREAMBLE, "",
           "| n | ghosts | constant: max | best distribution | its max | constant / best | distributions better |",
           "|---|---|---|---|---|---|---|"]
    for n in sizes:
        for g in (False, True):
            mine = [(c, r) for c, r in zip(cases, results) if c.n == n and c.ghost == g]
            constant = next(r[1] for c, r in mine if c.h_wall_ratio == 1)
            varying = [(c, r) for c, r in mine if c.h_wall_ratio != 1]
            best, (_, largest) = min(varying, key=lambda item: item[1][1])
            better = sum(r[1] < constant for _, r in varying)
            out.append(f"| {n} | {'yes' if g else 'no'} | {constant:.4f} | {best.h_wall_ratio:g} / {best.h_blend:g} "
                       f"| {largest:.4f} | {constant / largest:.1f} | {better} of {len(varying)} |")
    return "A varying smoothing length at the untuned h/dx = 1.28", out


TABLES = {"lattice_factor": lattice_factor, "optimum": optimum, "fd_vs_sph": fd_vs_sph, "kernels": kernels,
          "varying_h_untuned": varying_h_untuned}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="+", choices=list(TABLES), default=list(TABLES))
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (default: 2)")
    record.add_options(parser)
    args = record.parse(parser, argv)
    args.out_dir.mkdir(parents=True, exist_ok=True)
    for name in args.only:
        start = time.perf_counter()
        title, lines = TABLES[name](args.jobs, args.tiny)
        write(name, title, lines, time.perf_counter() - start, args.out_dir, args.tiny)


if __name__ == "__main__":
    main()
