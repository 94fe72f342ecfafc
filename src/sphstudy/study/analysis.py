"""The study's analysis frames, each computed from a table of ``table.build_table`` (pandas, one
row per case): the timing comparison, cost against accuracy with its Pareto front, a moving scene's
rows per case and output time and its error against the Peclet number; and ``write_csv``, the CSV
written beside each figure drawn from one (``drawing`` draws them; this module draws nothing, so it
loads no matplotlib).
"""
import math

import numpy as np
import pandas as pd

from .figures import check_figures
from .table import HAS_OUTPUT, TIMINGS, case_axes, final_rows, grid_axes, without_unused

# Conventional SPH (Rook et al. 2007): h/dx = 1, no ghosts.
CONVENTIONAL_H_OVER_DX = 1.0
# The paper's timing comparison: (label, ghost, h/dx), None standing for the grid optimum of that
# ghost setting (its own: with ghosts and without, the optima may differ).
CONFIGURATIONS = (("ghosts at h_opt", True, None), ("no ghosts at h_opt", False, None),
                  ("conventional (h/dx = 1, no ghosts)", False, CONVENTIONAL_H_OVER_DX))
# Whole-run times (s) quoted for them by the paper (its Matlab code) and Rook et al. 2007, at n = 41.
QUOTED_N = 41
_PAPER = "quoted: the paper (Matlab, n = 41, leapfrog), other machine"
QUOTED_SECONDS = ((31.82, _PAPER), (23.53, _PAPER),
                  (87.0, "quoted: Rook et al. 2007 (implicit, AMD CPU), other machine"))
# The source of a measured row of the timing comparison.
MEASURED = "measured here"


def absent(value):
    """Whether a setting's ``value`` is absent (a case does not use it): NaN, None or ''."""
    return value is None or (isinstance(value, str) and not value) or (
        isinstance(value, (float, np.floating)) and math.isnan(value))


def scheme_label(row):
    """How a moving case was solved, in words: SPH, its Laplacian and the remedies it uses (a
    remeshing every so many steps, a shift), the grid's advection, or the spectral method; only
    the settings the case uses."""
    if row.method == "spectral":
        return "spectral"
    if row.method != "sph":
        return f"grid {row.advection}"
    remedies = []
    remesh = getattr(row, "remesh_every", 0)
    if not absent(remesh) and int(remesh):
        remedies.append(f"remeshed every {int(row.remesh_every)}")
    if getattr(row, "shifting", "none") not in ("none", None) and isinstance(row.shifting, str):
        remedies.append(f"{row.shifting} shift")
    return f"SPH {row.laplacian}" + (f", {', '.join(remedies)}" if remedies else "")


# The per-case settings a moving scene's figures name its schemes by (``scheme_label``).
SCHEME_COLUMNS = ["method", "laplacian", "advection", "remesh_every", "shifting"]


def moving_frame(table, values):
    """One row per completed case and output time it has: its ``case`` name, scheme
    (``scheme_label``), n, Pe and the per-time ``values`` (e.g. max_abs_error, spacing_ratio): what
    the moving scenes' figures draw, against time and Pe."""
    names = ["n", *SCHEME_COLUMNS, "peclet", "status"]
    present = [name for name in [*names, *values] if name in table]
    frame = table[[*present, HAS_OUTPUT]].reset_coords().to_dataframe().reset_index()
    frame = frame[frame[HAS_OUTPUT] & (frame.status == "completed")].copy()
    for name in [*names, *values]:
        if name not in frame:
            frame[name] = table.attrs.get(name, math.nan)
    frame = without_unused(frame)
    frame["scheme"] = [scheme_label(row) for row in frame.itertuples()]
    return frame


def peclet_frame(table):
    """One row per completed case: the scheme (``scheme_label``), n, Pe, h/dx (SPH's only), max
    |error| at t_end (% of Ti - Tb) and the solve and whole-case times: the moving scene's error
    against the Peclet number."""
    names = ["case", "n", *SCHEME_COLUMNS, "h_over_dx", "peclet", "status", "max_abs_error",
             "solve_seconds", "case_seconds"]
    frame = final_rows(table, names)
    frame = frame[frame.status == "completed"].copy()
    frame.insert(1, "scheme", [scheme_label(row) for row in frame.itertuples()])
    frame = frame.drop(columns=["status", *SCHEME_COLUMNS[1:]])
    return frame.sort_values(["scheme", "n", "peclet"]).reset_index(drop=True)


def moving_speed_frame(table):
    """``peclet_frame`` with ``pareto`` per Pe: no other case of the same problem (Pe) is both at
    least as accurate and faster in solve time."""
    frame = peclet_frame(table).sort_values(["peclet", "max_abs_error", "solve_seconds"])
    fastest = frame.groupby("peclet").solve_seconds.transform(lambda t: t.cummin().shift(fill_value=np.inf))
    return frame.assign(pareto=(frame.solve_seconds < fastest).to_numpy()).reset_index(drop=True)


def speed_frame(table):
    """One row per completed case: its swept parameters, method, h/dx, dt used, max |error| at
    t_end, solve time and ``pareto``: no other case is both at least as accurate and faster (the
    front a user picks from)."""
    names = dict.fromkeys(["case", "n", "method", "h_over_dx", *case_axes(table), "status", "dt_used",
                           "max_abs_error", "solve_seconds"])
    frame = final_rows(table, list(names))
    frame = frame[frame.status == "completed"].sort_values(["max_abs_error", "solve_seconds"])
    fastest_so_far = frame.solve_seconds.cummin().shift(fill_value=np.inf)
    return frame.assign(pareto=(frame.solve_seconds < fastest_so_far).to_numpy()).reset_index(drop=True)


def timing_frame(table):
    """Ghosts vs no ghosts, each at its own grid optimum (``h_opt_grid`` of its ghost setting), vs
    conventional SPH, for every combination of the axes other than h_over_dx and ghost: measured
    solve, build and whole-case seconds (``case_seconds``: build, eigenvalues, stepping and exact
    solution; NaN for files without it) and the errors at the final time, then the whole-run times
    quoted by the paper and Rook et al. (other machines) as their case_seconds."""
    check_figures(["timing"], grid_axes(table), "the table")
    others = table.h_opt_grid.isel(ghost=0)  # one row each combination of the other axes
    final = table.isel(time=-1)
    rows = []
    for index in np.ndindex(others.shape):
        where = {d: others[d].values[i] for d, i in zip(others.dims, index)}
        for label, ghost, h_over_dx in CONFIGURATIONS:
            if ghost not in table.ghost:
                continue
            if h_over_dx is None:
                h_over_dx = float(table.h_opt_grid.sel(**where, ghost=ghost))
            if h_over_dx not in table.h_over_dx:
                continue
            point = final.sel(**where, ghost=ghost, h_over_dx=h_over_dx)
            measured = {name: float(point[name]) if name in point else math.nan
                        for name in (*TIMINGS, "max_abs_error", "centre_error")}
            rows.append({**where, "configuration": label, "source": MEASURED,
                         "case": str(point.case.values), "status": str(point.status.values),
                         "h_over_dx": h_over_dx, "ghost": ghost, **measured})
    quoted = [{"n": QUOTED_N, "configuration": label, "source": source, "case_seconds": seconds}
              for (label, _, _), (seconds, source) in zip(CONFIGURATIONS, QUOTED_SECONDS)]
    return pd.DataFrame(rows + quoted)


def write_csv(frame, path):
    """``frame``'s rows to the CSV ``path`` (no index column: a row is a case, or a case at an output
    time); ``frame``, for the figure drawn from it."""
    frame.to_csv(path, index=False)
    return frame
