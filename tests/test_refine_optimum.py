"""h_opt by root finding on real runs: each refined crossing and minimum, checked by further runs."""
import math

import numpy as np
import pytest
import xarray as xr

from sphstudy import Case, CaseError
from sphstudy.study.lattice_factor import lattice_factor, lattice_factor_error
from sphstudy.study.refine_optimum import XTOL, brackets, final_errors, optimise

GRID = [0.9, 1.0, 1.1, 1.2, 1.25, 1.3, 1.4, 1.5, 1.6]


def template(h_over_dx, ghost=True):
    return Case(n=21, h_over_dx=h_over_dx, ghost=ghost, dt=0.01, t_end=8.0, times=(8.0,))


def study_table(ghosts=(True,)):
    """A study table over h_over_dx (and ghost) from real runs, as the table step lays it out."""
    cases = [[template(h, g) for h in GRID] for g in ghosts]
    errors = np.array([[final_errors(c) for c in line] for line in cases])  # (ghost, h, 2)
    dims = ("ghost", "h_over_dx", "time")
    return xr.Dataset(
        {"centre_error": (dims, errors[..., :1]), "max_abs_error": (dims, errors[..., 1:]),
         "case": (dims[:2], [[c.name() for c in line] for line in cases])},
        coords={"ghost": list(ghosts), "h_over_dx": GRID, "time": [8.0]})


@pytest.mark.slow
def test_every_crossing_is_bracketed_to_the_tolerance_by_real_runs():
    table = study_table()
    found = optimise(table)
    crossings = found[found.kind == "zero crossing"]
    grid_errors = table.centre_error.sel(ghost=True).values[:, 0]
    assert len(crossings) == int(np.sum(grid_errors[:-1] * grid_errors[1:] < 0)) == 4
    for row in crossings.itertuples():
        assert row.bracket_low < row.h_over_dx < row.bracket_high
        # Runs at h_opt -/+ 2 xtol, made here and not by the root finder, lie on either side of zero.
        below = final_errors(template(row.h_over_dx - 2 * XTOL))[0]
        above = final_errors(template(row.h_over_dx + 2 * XTOL))[0]
        assert below * above < 0
        assert abs(row.centre_error) <= max(abs(below), abs(above))


@pytest.mark.slow
def test_the_max_error_minimum_is_below_its_grid_neighbours_and_its_own_neighbours():
    table = study_table()
    best = optimise(table).query("kind == 'max error minimum'").iloc[0]
    grid = table.max_abs_error.sel(ghost=True).values[:, 0]
    assert best.max_abs_error <= grid.min()
    for step in (-3 * XTOL, 3 * XTOL):
        assert best.max_abs_error <= final_errors(template(best.h_over_dx + step))[1] + 1e-12


def test_brackets_skip_failed_cases_and_keep_the_minimum_inside():
    h = [1.0, 1.1, 1.2, 1.3, 1.4]
    centre = [1.0, -1.0, math.nan, -2.0, 3.0]
    largest = [1.0, 1.0, math.nan, 2.0, 0.5]
    assert brackets(h, centre, largest) == [("crossing", 1.0, 1.1), ("crossing", 1.3, 1.4),
                                            ("minimum", 1.1, 1.4)]


def test_optimise_needs_an_h_over_dx_axis(tmp_path, capsys, monkeypatch):
    from sphstudy.study import table as tables
    from sphstudy.cli import main

    table = study_table().isel(h_over_dx=0, drop=True)
    with pytest.raises(CaseError, match="h_over_dx axis.*axes: ghost"):
        optimise(table)
    monkeypatch.setattr(tables, "load_table", lambda path: table)  # a study table read, without h
    assert main(["optimise", str(tmp_path / "errors.nc"), "-o", str(tmp_path / "h.csv")]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "h_over_dx axis" in err
    assert not (tmp_path / "h.csv").exists()


def test_the_lattice_factor_predicts_the_error_floor_sign():
    """Below S = 1 the plate diffuses too slowly (T too hot: negative error), above too fast."""
    for h in (0.9, 1.2, 1.28, 1.4):
        error = lattice_factor_error(Case(h_over_dx=h), 8.0)
        assert np.sign(error) == np.sign(lattice_factor(h) - 1)
