"""Heat wound up by a cellular flow: what the study of params/cellular.yaml measured, as tables.

Run:  snakemake -j2 --configfile params/cellular.yaml && python benchmarks/cellular.py
Reads the study's case files (results/cellular/cases; ``--cases`` for another folder) and writes
docs/measured/cellular.md with host, date and commit: the max |error| (percent of Ti - Tb) of every
scheme at every output time, Pe and n; SPH's convergence orders from n to 2n; from which Pe each
SPH variant beats WENO5 and MUSCL at equal n and at equal cost (the grid's error interpolated, in
log-log, at the SPH case's solve seconds); the disorder against the error; the seconds of each
scheme; the study's wall time from its Snakemake benchmark files. ``--tiny`` runs one small case of
each scheme in this process instead (for the tests; its numbers measure nothing).
"""
import argparse
import math
from pathlib import Path

import numpy as np
import pandas as pd

from record import add_options, parse, recorded  # the sibling module (this folder is on sys.path when run)
from sphstudy.study.analysis import scheme_label
from sphstudy.study.table import load_runs

ROOT = Path(__file__).resolve().parents[1]
GRIDS = ("grid weno5", "grid muscl")


def frame_of(runs):
    """The completed runs with their scheme, Pe and the seconds of each case."""
    runs = runs[runs.status == "completed"].copy()
    runs["scheme"] = [scheme_label(row) for row in runs.itertuples()]
    runs["pe"] = runs.peclet
    return runs


def pe_text(pe):
    return "0" if pe == 0 else f"{pe:g}"


def error_tables(frame):
    """Max |error| (%) per scheme and n (rows) and output time (columns), one table per Pe."""
    for pe in sorted(frame.pe.unique()):
        rows = frame[frame.pe == pe]
        times = sorted(rows.time.unique())
        print(f"\n### Pe = {pe_text(pe)}: max |error| [% of Ti - Tb]\n")
        print("| scheme | n | " + " | ".join(f"t = {t:g} s" for t in times) + " | solve s | steps |")
        print("|---|---|" + "---|" * (len(times) + 2))
        for (scheme, n), case in rows.groupby(["scheme", "n"]):
            found = dict(zip(case.time, case.max_abs_error))
            last = case.sort_values("time").iloc[-1]
            print(f"| {scheme} | {n} | " + " | ".join(f"{found[t]:.3g}" if t in found else "-" for t in times)
                  + f" | {last.solve_seconds:.3g} | {int(last.n_steps)} |")


def failures(runs):
    """The cases that did not complete, and why (first words)."""
    failed = runs[runs.status != "completed"].drop_duplicates("case")
    if failed.empty:
        return
    print("\n### Cases that did not complete\n")
    print("| case | status | when (s) | reason |")
    print("|---|---|---|---|")
    for row in failed.itertuples():
        reason = str(row.reason)[:110].replace("|", "/")
        print(f"| {row.case} | {row.status} | {getattr(row, 'failed_time', math.nan):.3g} | {reason} |")


def orders(frame):
    """Convergence order log2(e_n / e_2n) at each output time, per scheme and Pe."""
    print("\n### Orders from n to 2n: log2(error at n / error at 2n)\n")
    print("| Pe | scheme | n -> 2n | " + " | ".join(f"t = {t:g} s" for t in sorted(frame.time.unique())) + " |")
    print("|---|---|---|" + "---|" * frame.time.nunique())
    for (pe, scheme), rows in frame.groupby(["pe", "scheme"]):
        table = rows.pivot_table(index="n", columns="time", values="max_abs_error")
        for n in table.index:
            if 2 * n in table.index:
                cells = [f"{math.log2(table.loc[n, t] / table.loc[2 * n, t]):.2f}"
                         if np.isfinite(table.loc[n, t]) and np.isfinite(table.loc[2 * n, t]) else "-"
                         for t in sorted(frame.time.unique()) if t in table.columns]
                print(f"| {pe_text(pe)} | {scheme} | {n} -> {2 * n} | " + " | ".join(cells) + " |")


def at_equal_cost(grid, seconds):
    """The grid scheme's max |error| at ``seconds`` of solve time, interpolated in log-log along its
    n sequence (NaN outside the range it measured)."""
    grid = grid.sort_values("solve_seconds")
    if len(grid) < 2 or not grid.solve_seconds.min() <= seconds <= grid.solve_seconds.max():
        return math.nan
    return float(np.exp(np.interp(np.log(seconds), np.log(grid.solve_seconds), np.log(grid.max_abs_error))))


def crossover(frame):
    """Each SPH variant's error at t_end over each grid scheme's, at equal n and at equal cost."""
    final = frame.sort_values("time").groupby("case").tail(1)
    print("\n### SPH against the grid at t_end: SPH's error / the grid's (below 1: SPH wins)\n")
    print("| Pe | SPH variant | n | SPH error | / WENO5 equal n | / MUSCL equal n | / WENO5 equal cost "
          "| / MUSCL equal cost | / spectral equal n |")
    print("|---|---|---|---|---|---|---|---|---|")
    for (pe, scheme, n), sph in final[final.method == "sph"].groupby(["pe", "scheme", "n"]):
        row = sph.iloc[0]
        same = final[(final.pe == pe) & (final.time == row.time)]
        cells = []
        for grid in GRIDS:
            match = same[(same.scheme == grid) & (same.n == n)]
            cells.append(f"{row.max_abs_error / match.max_abs_error.iloc[0]:.3g}" if len(match) else "-")
        for grid in GRIDS:
            ratio = row.max_abs_error / at_equal_cost(same[same.scheme == grid], row.solve_seconds)
            cells.append(f"{ratio:.3g}" if np.isfinite(ratio) else "-")
        spectral = same[(same.scheme == "spectral") & (same.n == n)]
        cells.append(f"{row.max_abs_error / spectral.max_abs_error.iloc[0]:.3g}" if len(spectral) else "-")
        print(f"| {pe_text(pe)} | {scheme} | {n} | {row.max_abs_error:.3g} | " + " | ".join(cells) + " |")


def disorder(frame):
    """The disorder measures of the SPH cases at each output time, beside their error."""
    sph = frame[frame.method == "sph"]
    if sph.empty or "spacing_ratio" not in sph:
        return
    print("\n### Disorder of the SPH particles and the error it drives\n")
    print("| Pe | SPH variant | n | t (s) | spacing ratio | Brookshaw's error on r^2 | max moment condition "
          "| max error [%] |")
    print("|---|---|---|---|---|---|---|---|")
    for row in sph.sort_values(["pe", "scheme", "n", "time"]).itertuples():
        print(f"| {pe_text(row.pe)} | {row.scheme} | {row.n} | {row.time:g} | {row.spacing_ratio:.3g} | "
              f"{row.quadratic_error:.3g} | {row.moment_condition:.3g} | {row.max_abs_error:.3g} |")


def references(runs):
    """The references the cases were measured against, with their error estimates."""
    if "reference" not in runs:
        return
    print("\n### References (converged spectral; estimates in units of Ti - Tb)\n")
    print("| reference | its error estimate (the larger of N vs N/2 and dt vs 2 dt, max over outputs) |")
    print("|---|---|")
    for name, rows in runs.dropna(subset=["reference"]).groupby("reference"):
        print(f"| {name} | {rows.reference_error.iloc[0]:.3g} |")


def wall(folder):
    """The study's wall and CPU time from Snakemake's benchmark files (s), per rule kind."""
    files = sorted(Path(folder).rglob("*.tsv"))
    if not files:
        return
    rows = [pd.read_csv(path, sep="\t").assign(kind=path.parent.name) for path in files]
    total = pd.concat(rows)
    print("\n### Seconds of the study's jobs (Snakemake benchmark files)\n")
    print("| jobs | count | wall s (sum) | CPU s (sum) |")
    print("|---|---|---|---|")
    for kind, group in total.groupby("kind"):
        print(f"| {kind} | {len(group)} | {group.s.sum():.1f} | {group.cpu_time.sum():.1f} |")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=Path, default=ROOT / "results" / "cellular" / "cases")
    parser.add_argument("--benchmarks", type=Path, default=ROOT / "results" / "benchmarks" / "cellular")
    add_options(parser)
    args = parse(parser, argv)
    if args.tiny:
        args.cases = tiny_study(args.out_dir)
    runs = load_runs(args.cases)
    with recorded("cellular", args.out_dir, __file__, argv):
        print(f"Study: {args.cases} ({runs.case.nunique()} cases). Errors: max |T - T_ref| over the "
              "unknowns, in percent of Ti - Tb, T_ref the converged spectral reference at each "
              "unknown's own position.")
        frame = frame_of(runs)
        error_tables(frame)
        failures(runs)
        orders(frame)
        crossover(frame)
        disorder(frame)
        references(runs)
        wall(args.benchmarks)


def tiny_study(folder):
    """One small case of each scheme, solved here, into ``folder``/cases (for --tiny)."""
    from sphstudy.cases.case import Case
    from sphstudy.files.netcdf import write_case
    from sphstudy.running.solver import RunFailure, solve

    cases = Path(folder) / "cases"
    cases.mkdir(parents=True, exist_ok=True)
    small = {"scene": "cellular", "n": 16, "L": 8.0, "c0x": 2.0, "c0y": 3.0, "t_end": 1.0, "times": (0.5, 1.0),
             "alpha": 0.01}
    for n in (16, 32):
        for extra in ({}, {"remesh_every": 1}, {"method": "fd", "advection": "weno5"}, {"method": "fd"},
                      {"method": "spectral"}):
            case = Case(**{**small, "n": n, **extra})
            try:
                data = solve(case)
            except RunFailure as failure:
                data = failure.record
            write_case(data, cases / f"{case.name()}.nc")
    return cases


if __name__ == "__main__":
    main()
