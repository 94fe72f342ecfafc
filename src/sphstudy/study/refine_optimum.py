"""h_opt found exactly: root finding on real runs between the bracketing grid points of a study.

A study's grid locates the optimum only to its spacing, and its interpolated zero crossings assume
the error is linear between grid points (it is not: the coarse grid's crossings near h/dx 0.96 were
0.03 off). Here every bracket of a study table, per combination of the other axes (n, ghost, kernel,
Laplacian, ...), is refined by running the case itself at new h/dx:

- every zero crossing of the signed centre error at the final time, by Brent's root finder
  (``scipy.optimize.brentq``) inside each grid interval whose ends have opposite signs;
- the minimum of the max |error| at the final time, by Brent's bounded minimiser
  (``scipy.optimize.minimize_scalar``) between the grid neighbours of the grid minimum.

Both stop once h/dx is known to ``xtol`` (default 1e-4).
"""
import math
import sys
from functools import partial
from pathlib import Path

import numpy as np

from ..cases.cost import threads_for
from ..cases.names import case_from_name
from ..common.parameters import CaseError
from ..common.workers import end_with_starter, in_processes, use_threads

# h/dx tolerance of the root finder and the minimiser.
XTOL = 1e-4
COLUMNS = ["kind", "h_over_dx", "centre_error", "max_abs_error", "bracket_low", "bracket_high",
           "runs", "time", "xtol"]


def final_errors(case):
    """(centre error, max |error|) at the final output time of ``case`` (percent of Ti), from a real
    run; (nan, nan) if the case is refused or unstable."""
    from ..running.solver import RunFailure, solve

    try:
        data = solve(case)
    except RunFailure:
        return math.nan, math.nan
    return (float(data.data_vars["centre_error"][1][-1]), float(data.data_vars["max_abs_error"][1][-1]))


class _Runs:
    """The errors of ``template`` at any h/dx, each h/dx run once."""

    def __init__(self, template):
        self.template = template
        self.seen = {}

    def __call__(self, h_over_dx):
        h_over_dx = float(h_over_dx)
        if h_over_dx not in self.seen:
            self.seen[h_over_dx] = final_errors(self.template.replace(h_over_dx=h_over_dx))
        return self.seen[h_over_dx]


def zero_crossing(template, low, high, xtol=XTOL):
    """The h/dx in [low, high] where the centre error of ``template`` changes sign (its ends must
    have opposite signs), as a row of ``COLUMNS``."""
    from scipy.optimize import brentq

    runs = _Runs(template)
    h = brentq(lambda value: runs(value)[0], low, high, xtol=xtol)
    centre, largest = runs(h)
    return {"kind": "zero crossing", "h_over_dx": h, "centre_error": centre, "max_abs_error": largest,
            "bracket_low": low, "bracket_high": high, "runs": len(runs.seen)}


def max_error_minimum(template, low, high, xtol=XTOL):
    """The h/dx in [low, high] of smallest max |error| of ``template``, as a row of ``COLUMNS``."""
    from scipy.optimize import minimize_scalar

    runs = _Runs(template)
    found = minimize_scalar(lambda value: runs(value)[1], bounds=(low, high), method="bounded",
                            options={"xatol": xtol})
    centre, largest = runs(found.x)
    return {"kind": "max error minimum", "h_over_dx": float(found.x), "centre_error": centre,
            "max_abs_error": largest, "bracket_low": low, "bracket_high": high,
            "runs": len(runs.seen)}


def brackets(h, centre, largest):
    """The searches one line of a study asks for: ("crossing", low, high) for every grid interval
    whose centre errors have opposite signs, and ("minimum", low, high) around the grid point of
    smallest max |error|. Non-finite points (failed cases) are left out; ``h`` ascending."""
    keep = np.isfinite(centre) & np.isfinite(largest)
    h, centre, largest = np.asarray(h, float)[keep], np.asarray(centre)[keep], np.asarray(largest)[keep]
    found = [("crossing", h[i], h[i + 1]) for i in np.flatnonzero(centre[:-1] * centre[1:] < 0)]
    if h.size >= 3:
        best = int(np.clip(np.argmin(largest), 1, h.size - 2))
        found.append(("minimum", h[best - 1], h[best + 1]))
    return found


def tasks(table):
    """(where, template case, search) for every search of a study table with an h_over_dx axis:
    ``where`` the values of the other axes, the template the case at the bracket's lower end."""
    if "h_over_dx" not in table.dims:
        axes = ", ".join(d for d in table.case.dims) or "none"
        raise CaseError(f"optimise needs a study table with an h_over_dx axis (h_over_dx under the "
                        f"config's grid); this table's axes: {axes}")
    final = table.isel(time=-1)
    others = [d for d in table.case.dims if d != "h_over_dx"]
    h = table.h_over_dx.values
    found = []
    for index in np.ndindex(*(table.sizes[d] for d in others)):
        where = {d: table[d].values[i] for d, i in zip(others, index)}
        line = final.isel(dict(zip(others, index)))
        names = [str(name) for name in line.case.values]
        for search in brackets(h, line.centre_error.values, line.max_abs_error.values):
            template = case_from_name(names[int(np.searchsorted(h, search[1]))])
            found.append((where, template, search))
    return found


def _run(task, xtol, cores):
    """One search (a row), on numba threads for ``cores`` (``cost.threads_for``)."""
    where, template, (kind, low, high) = task
    use_threads(threads_for(template, cores))
    search = zero_crossing if kind == "crossing" else max_error_minimum
    return {**{k: (v.item() if isinstance(v, np.generic) else v) for k, v in where.items()},
            **search(template, float(low), float(high), xtol), "time": template.t_end, "xtol": xtol}


def optimise(table, xtol=XTOL, jobs=1):
    """Every refined zero crossing and max-error minimum of a study table (see the module doc), one
    row each: the other axes, then ``COLUMNS``; the searches run in ``jobs`` processes (one
    numba thread each; a single search on threads for its work per step)."""
    import pandas as pd  # here: the sphstudy command imports this module, a run needs no pandas

    found = tasks(table)
    if jobs > 1 and len(found) > 1:
        rows = list(in_processes(partial(_run, xtol=xtol, cores=1), found, jobs))
    else:
        rows = [_run(task, xtol, jobs) for task in found]
    others = [d for d in table.case.dims if d != "h_over_dx"]
    frame = pd.DataFrame(rows, columns=[*others, *COLUMNS])
    return frame.sort_values([*others, "kind", "h_over_dx"], kind="stable").reset_index(drop=True)


def csv_problem(path):
    """Why ``path`` is not the CSV ``optimise`` writes (None if it is one): for ``sphstudy figures
    --refined``, which draws its rows."""
    import pandas as pd  # here: the sphstudy command imports this module, a run needs no pandas

    if not Path(path).is_file():
        return "no such file (the CSV of sphstudy optimise)"
    try:
        frame = pd.read_csv(path)
    except (pd.errors.EmptyDataError, pd.errors.ParserError, UnicodeDecodeError, ValueError) as error:
        return f"not a readable CSV ({str(error).splitlines()[0] if str(error) else 'empty'})"
    missing = [c for c in COLUMNS if c not in frame.columns]
    if missing:
        return (f"not the CSV of sphstudy optimise (no column {', '.join(missing)}); "
                "give the h_opt.csv it writes")
    if not len(frame):
        return "no rows (no refined optimum in it); rerun sphstudy optimise"
    return None


def add_command(sub):
    """The ``sphstudy optimise`` subcommand: a study table's optimum refined by real runs, to CSV."""
    parser = sub.add_parser("optimise", help="refine a study's zero crossings and max-error minimum "
                            "of h/dx by root finding on real runs")
    parser.add_argument("table", help="the study table (errors.nc) or the folder holding it")
    parser.add_argument("-o", "--output", required=True, help="CSV file to write (h_opt.csv)")
    parser.add_argument("--xtol", type=float, default=XTOL, help=f"h/dx tolerance (default: {XTOL:g})")
    parser.add_argument("--jobs", type=int, default=1, help="worker processes (default: 1)")
    parser.set_defaults(handler=_command)


def _command(args):
    from ..files.netcdf import atomic_path
    from ..files.paths import CannotWrite, check_output
    from .table import load_table

    if not 0 < args.xtol < 1 or args.jobs < 1:
        print(f"sphstudy optimise: --xtol {args.xtol:g} must be in (0, 1) and --jobs {args.jobs} >= 1",
              file=sys.stderr)
        return 2
    check_output("-o", args.output)  # before any run: a folder, an unwritable place, a bad name
    end_with_starter()  # a Snakemake job: its searches (and their workers) stop when Snakemake does
    table = load_table(args.table)
    frame = optimise(table, args.xtol, args.jobs)
    if not len(frame):
        print(f"sphstudy optimise: {args.table}: no bracket to refine (no grid interval of h/dx where "
              "the centre error changes sign, and no interior minimum of the max error); nothing "
              f"written to {args.output}", file=sys.stderr)
        return 1
    print(frame.to_string(index=False))  # first: the work shows even if the write then fails
    try:
        with atomic_path(args.output) as tmp:
            frame.to_csv(tmp, index=False)
    except OSError as error:
        raise CannotWrite(f"{error}; the refined optimum is printed above") from None
    return 0
