"""The optimum smoothing length on a study table: per combination of the other axes, the grid
h/dx of smallest |centre error| at the final output time and every zero crossing of the signed
error, interpolated linearly between neighbouring h/dx (the paper's Fig. 3)."""
import math

import numpy as np
import pandas as pd

# The variables with_optimum adds to a table.
OPTIMUM_VARIABLES = ("h_opt_grid", "centre_error_at_h_opt", "h_zero_crossing")


def zero_crossings(h, error):
    """Where the piecewise-linear interpolant of error(h) is zero: grid points with error exactly 0,
    and one linearly interpolated point inside every interval whose ends have opposite signs.
    Non-finite points (failed cases) are left out. ``h`` ascending."""
    keep = np.isfinite(error)
    h, error = np.asarray(h, float)[keep], np.asarray(error, float)[keep]
    sign = np.sign(error)
    i = np.flatnonzero(sign[:-1] * sign[1:] < 0)
    inside = h[i] - error[i] * (h[i + 1] - h[i]) / (error[i + 1] - error[i])
    return np.sort(np.concatenate([h[error == 0], inside]))


def grid_minimum(h, error):
    """(h, error) at the grid point of smallest |error|; (nan, nan) if no point is finite."""
    keep = np.flatnonzero(np.isfinite(error))
    if not keep.size:
        return math.nan, math.nan
    best = keep[np.argmin(np.abs(np.asarray(error)[keep]))]
    return float(h[best]), float(error[best])


def with_optimum(table):
    """``table`` plus, for every combination of the axes other than h_over_dx, the optimum of the
    centre error at the final output time: ``h_opt_grid`` and ``centre_error_at_h_opt`` (the grid
    point of smallest |centre error|) and ``h_zero_crossing`` (dimension ``crossing``: where the
    signed error, interpolated linearly between neighbouring h/dx, changes sign). A table without
    an h_over_dx axis is returned as it is."""
    if "h_over_dx" not in table.dims:
        return table
    error = table.centre_error.isel(time=-1)
    other = [d for d in error.dims if d != "h_over_dx"]
    values = error.transpose(*other, "h_over_dx").values
    shape, h = values.shape[:-1], table.h_over_dx.values
    curves = values.reshape(-1, h.size)
    best = np.array([grid_minimum(h, curve) for curve in curves]).reshape(*shape, 2)
    found = [zero_crossings(h, curve) for curve in curves]
    crossings = np.full((len(curves), max([1, *map(len, found)])), np.nan)
    for row, points in zip(crossings, found):
        row[: len(points)] = points
    at = f"at t = {float(error.time):g} s"
    table = table.assign(
        h_opt_grid=(other, best[..., 0], {"long_name": f"grid h/dx of smallest |centre error| {at}"}),
        centre_error_at_h_opt=(other, best[..., 1], {"long_name": f"centre error at h_opt_grid {at}"}),
        h_zero_crossing=((*other, "crossing"), crossings.reshape(*shape, -1),
                         {"long_name": f"h/dx where the centre error {at} changes sign (linear "
                                       "interpolation between grid points)"}),
    )
    table.attrs["optimum_time"] = float(error.time)
    return table


def optimum_frame(table):
    """The optimum as a flat table: per combination of the other axes, one row ``grid minimum``
    and one row per ``zero crossing``, with the h_over_dx and the centre error (percent) there."""
    if "h_opt_grid" not in table:
        return pd.DataFrame(columns=["kind", "h_over_dx", "centre_error", "time"])
    grid = _frame(table[["h_opt_grid", "centre_error_at_h_opt"]].reset_coords(drop=True))
    grid = grid.rename(columns={"h_opt_grid": "h_over_dx", "centre_error_at_h_opt": "centre_error"})
    crossing = _frame(table[["h_zero_crossing"]].reset_coords(drop=True)).dropna()
    crossing = crossing.drop(columns="crossing").rename(columns={"h_zero_crossing": "h_over_dx"})
    frame = pd.concat([grid.assign(kind="grid minimum"),
                       crossing.assign(kind="zero crossing", centre_error=0.0)])
    frame["time"] = table.attrs["optimum_time"]
    columns = ["kind", "h_over_dx", "centre_error", "time"]
    keys = [c for c in frame.columns if c not in columns]
    return frame[keys + columns].sort_values(keys + ["kind"], kind="stable")


def _frame(dataset):
    """A Dataset as a DataFrame with its dimensions as columns; one row if it has none (a study
    whose only axis is h_over_dx has one optimum)."""
    if not dataset.dims:
        return pd.DataFrame({name: [dataset[name].item()] for name in dataset.data_vars})
    return dataset.to_dataframe().reset_index()
