"""A smoothing length that varies in space against the best constant h (issue 13).

Run, after the study:  snakemake -j2 --configfile params/varying_h.yaml
                       python benchmarks/varying_h.py [--jobs 2] [--table results/varying_h]
                       [--tiny --out-dir FOLDER]
Reads results/varying_h/errors.csv (every line: n, ghost, h_wall_ratio, h_blend over the interior
h/dx; the constant h is h_wall_ratio = 1) and finds each line's smallest max |error| at t = 8 s by
Brent's bounded minimiser on real runs (``refine_optimum.max_error_minimum``, as ``sphstudy optimise``
does for a grid) around the grid minimum and inside every interval where the centre error changes
sign (``searches``), then reruns the best
constant and the best varying case of each (n, ghost) three times for their cost: neighbours,
nonzeros of A and the share of them off the fast product's shared stencil, the exact Euler limit,
and the fastest of three solve and case times. Writes docs/measured/varying_h.md with host, date
and commit. --tiny: no study needed, it runs and tables a tiny one first (``TINY_STUDY``, in
--out-dir), refines to 1e-2 in h/dx and times each case once.
"""
import argparse
import os
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr
from joblib import Parallel, delayed

from sphstudy.cases.names import case_from_name
from sphstudy.study.refine_optimum import brackets, max_error_minimum
from sphstudy.common.provenance import git_commit, run_metadata
from sphstudy.running.fixed_problem import build
from sphstudy.running.solver import solve

import record  # the sibling module (this folder is on sys.path when run)

TABLE = os.path.join("results", "varying_h")
LINE = ["n", "ghost", "h_wall_ratio", "h_blend"]
XTOL, TINY_XTOL = 1e-4, 1e-2  # h/dx: where the searches stop, and a tiny run's
# params/varying_h.yaml in small: n = 11, three h/dx, one distribution, the constant h beside it.
TINY_STUDY = """name: varying_h_tiny
grid: {n: [11], h_over_dx: [1.0, 1.2, 1.3], h_wall_ratio: [1.25], h_blend: [2.0], ghost: [false, true]}
fixed: {integrator: euler, dt: 0.001, t_end: 8.0, times: [8.0]}
cases:
""" + "".join(f"  - {{n: 11, h_over_dx: {h}, ghost: {g}}}\n" for g in ("false", "true") for h in (1.0, 1.2, 1.3))


def tiny_table(folder):
    """Run ``TINY_STUDY``'s cases and write their table into ``folder``, as the workflow would."""
    from sphstudy import run_case, write_case
    from sphstudy.study.configs import load_study
    from sphstudy.study.table import build_table, extra_table, write_table

    folder.mkdir(parents=True, exist_ok=True)
    (folder / "study.yaml").write_text(TINY_STUDY)
    study = load_study(folder / "study.yaml")
    for case in study.cases:
        write_case(run_case(case), folder / "cases" / f"{case.name()}.nc")
    write_table(build_table(study, folder / "cases"), folder / "errors.nc", csv=folder / "errors.csv",
                extra=extra_table(study, folder / "cases"))


def searches(final):
    """Every search of every line: (line, low, high, template name), and the line's grid minimum.

    The max error dips sharply where the centre error changes sign (it is the centre's there), so
    besides the grid minimum's neighbours every grid interval whose centre errors have opposite
    signs is searched (``refine_optimum.brackets``'s crossings): a notch between two grid points would
    otherwise be missed (the constant h at n = 81 without ghosts: 0.017 % at h/dx 1.085, against
    0.22 % at the grid's 1.1)."""
    found, grid = [], []
    for key, line in final.groupby(LINE):
        line = line.sort_values("h_over_dx")
        h, names = line.h_over_dx.values, line.case.values
        best = line.loc[line.max_abs_error.idxmin()]
        grid.append({**dict(zip(LINE, key)), "grid_h": best.h_over_dx, "grid_centre": best.centre_error,
                     "grid_max": best.max_abs_error})
        for _, low, high in brackets(h, line.centre_error.values, line.max_abs_error.values):
            found.append((key, low, high, names[int(np.searchsorted(h, low))]))
    return found, pd.DataFrame(grid)


def refine(search, xtol=XTOL):
    key, low, high, name = search
    found = max_error_minimum(case_from_name(name), float(low), float(high), xtol)
    return {**dict(zip(LINE, key)), "h_opt": found["h_over_dx"], "centre": found["centre_error"],
            "max": found["max_abs_error"], "runs": found["runs"], "template": name}


def cost(case, repeats=3):
    """Neighbours, nonzeros, correction share, Euler limit and the fastest solve / case seconds."""
    _, _, op, _ = build(case)
    runs = [solve(case).attrs for _ in range(repeats)]
    first = runs[0]
    return {"neighbours_mean": first["neighbours_mean"], "nnz": op.A.nnz,
            "off_stencil": op.parts.data.size / op.A.nnz, "dt_limit_euler": first["dt_limit_euler"],
            "dt_limit_monaghan_cleary": first["dt_limit_monaghan_cleary"],
            "solve_seconds": min(r["solve_seconds"] for r in runs),
            "case_seconds": min(r["case_seconds"] for r in runs)}


def distribution(row):
    return "constant" if row.h_wall_ratio == 1 else f"{row.h_wall_ratio:g} / {row.h_blend:g}"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (default: 2)")
    parser.add_argument("--table", type=Path, default=Path(TABLE),
                        help=f"the study's table folder (default {TABLE}; --tiny: its own)")
    record.add_options(parser)
    args = record.parse(parser, argv)
    jobs, xtol, repeats = (args.jobs, TINY_XTOL, 1) if args.tiny else (args.jobs, XTOL, 3)
    if args.tiny:
        args.table = args.out_dir / "varying_h_tiny"
        tiny_table(args.table)
    runs = pd.read_csv(args.table / "errors.csv")
    with xr.open_dataset(args.table / "errors.nc") as table:
        study_commit = table.attrs.get("sphstudy_commit", "mixed")
    final = runs[(runs.time == 8.0) & (runs.status == "completed")]
    final = final.fillna({"h_blend": 0.0})  # a constant h has no blend (absent in its rows): one line
    found, grid = searches(final)
    refined = pd.DataFrame(Parallel(n_jobs=jobs)(delayed(refine)(search, xtol) for search in found))
    runs_per_line = refined.groupby(LINE).runs.sum().rename("runs")
    searched = refined.groupby(LINE).size().rename("searches")
    best_found = refined.loc[refined.groupby(LINE)["max"].idxmin()].drop(columns="runs").set_index(LINE)
    lines = grid.set_index(LINE).join([best_found, searched, runs_per_line]).reset_index()
    lines["distribution"] = [distribution(row) for row in lines.itertuples()]

    meta = run_metadata()
    out = ["# A smoothing length that varies in space: measured", "",
           "Written by `python benchmarks/varying_h.py`; see "
           "[../study.md](../study.md#a-smoothing-length-that-varies-in-space).", "",
           f"Study table `{args.table}` (`params/varying_h.yaml`) of commit {study_commit}; "
           f"refinement and costs: host {meta['host_machine']}, {os.cpu_count()} cores (shared VM), "
           f"{meta['date_created']}, commit {git_commit()}.", "",
           "Euler, dt = 1 ms, t = 8 s; errors in percent of Ti (centre signed, max over the interior "
           "particles). Distribution: h_wall_ratio / h_blend (dx); constant: h_wall_ratio = 1. Grid: "
           "the line's best h/dx of the config's; refined: the smallest max error found by Brent's "
           "bounded minimiser (to 1e-4 in h/dx, on real runs) between the grid minimum's neighbours "
           "and inside every grid interval where the centre error changes sign (searches: how many; "
           "runs: cases run for them).", ""]
    best = {}
    for (n, ghost), group in lines.groupby(["n", "ghost"]):
        group = group.sort_values("max")
        best[(n, ghost)] = (group[group.h_wall_ratio == 1].iloc[0], group[group.h_wall_ratio != 1].iloc[0])
        out += [f"## n = {n}, {'ghosts' if ghost else 'no ghosts'}", "",
                "| distribution | grid h/dx | grid centre | grid max | refined h/dx | centre | max | searches | runs |",
                "|---|---|---|---|---|---|---|---|---|"]
        for row in group.itertuples():
            out.append(f"| {row.distribution} | {row.grid_h:g} | {row.grid_centre:+.4f} | {row.grid_max:.4f} | "
                       f"{row.h_opt:.4f} | {row.centre:+.4f} | {row.max:.4f} | {row.searches} | {row.runs} |")
        out.append("")

    out += ["## Cost of the best constant and the best varying case", "",
            "At each refined optimum; neighbours: mean over interior particles (ghosts included); "
            "off stencil: share of A's nonzeros the fast product applies as its sparse correction "
            "(spmv.py); seconds: fastest of three.", "",
            "| n | ghosts | case | h/dx | max error | neighbours | nnz(A) | off stencil | Euler limit (s) "
            "| Monaghan-Cleary (s) | solve s | case s |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for (n, ghost), pair in best.items():
        for row in pair:
            template = case_from_name(row.template)
            case = template.replace(h_over_dx=float(round(row.h_opt, 4)))
            c = cost(case, repeats)
            out.append(f"| {n} | {'yes' if ghost else 'no'} | {row.distribution} | {case.h_over_dx:g} | "
                       f"{row['max']:.4f} | {c['neighbours_mean']:.2f} | {c['nnz']} | {c['off_stencil']:.2f} | "
                       f"{c['dt_limit_euler']:.5f} | {c['dt_limit_monaghan_cleary']:.5f} | "
                       f"{c['solve_seconds']:.3f} | {c['case_seconds']:.3f} |")
    out.append("")
    solve_ratio = final.groupby(["n", final.h_wall_ratio != 1]).solve_seconds.median().unstack()
    out += ["Median solve seconds over the config's cases (constant / varying): " + "; ".join(
        f"n = {n}: {r[False]:.3f} / {r[True]:.3f}" for n, r in solve_ratio.iterrows()), ""]
    args.out_dir.mkdir(parents=True, exist_ok=True)
    (args.out_dir / "varying_h.md").write_text("\n".join(out))
    print("\n".join(out))


if __name__ == "__main__":
    main()
