"""The run loader and the table (sphstudy.study.table): one row per case and time, grids and lists,
mixed code versions, rows at each case's own times, outcomes, all-or-none writes."""
import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from sphstudy import Case, load_runs, load_table
from sphstudy.study.table import (OUTCOME_COLUMNS, at_t_end, case_axes, final_rows, make_table, outcome,
                            write_table)


def test_load_runs_one_row_per_case_and_time(runs_folder):
    runs = load_runs(runs_folder)
    assert len(runs) == 2 * 2 + 3
    assert {f.name for f in dataclasses.fields(Case)} <= set(runs.columns)
    failed = runs[runs.status == "unstable"]
    assert list(failed.time) == [0.25, 0.5, 1.0] and failed.centre_error.isna().all()
    assert failed.solve_seconds.isna().all() and set(failed.reason) == {"dt too large"}
    for path, rows in runs[runs.status == "completed"].groupby("path"):
        with xr.open_dataset(path) as ds:
            np.testing.assert_array_equal(rows.centre_error, ds.centre_error.values)
            assert rows.solve_seconds.iloc[0] == ds.attrs["solve_seconds"]
            assert rows.ghost.iloc[0] == bool(ds.attrs["ghost"]) and rows.time.tolist() == [0.5, 1.0]


def test_table_holds_the_case_files_numbers(runs_folder, tmp_path):
    runs = load_runs(runs_folder)
    completed = runs[runs.status == "completed"]
    table = make_table(completed, ["ghost"], notes={runs.case[0]: {"expect": "completed"}})
    assert dict(table.centre_error.sizes) == {"ghost": 2, "time": 2}  # a grid: one dimension per axis
    for path in completed.path.unique():
        with xr.open_dataset(path) as ds:
            point = table.sel(ghost=bool(ds.attrs["ghost"]))
            np.testing.assert_array_equal(point.centre_error.values, ds.centre_error.values)
            assert float(point.lambda_max) == ds.attrs["lambda_max"] and str(point.status.values) == "completed"
    assert table.attrs["n"] == 11 and table.attrs["integrator"] == "euler" and table.attrs["dt"] == 0.01
    write_table(table, tmp_path / "errors.nc", csv=tmp_path / "errors.csv")
    back = load_table(tmp_path)
    xr.testing.assert_identical(back.centre_error, table.centre_error)
    assert back.ghost.dtype == bool and len(pd.read_csv(tmp_path / "errors.csv")) == 2 * 2


def test_a_study_of_mixed_code_versions_shows_in_its_table(runs_folder):
    runs = load_runs(runs_folder)
    completed = runs[runs.status == "completed"].copy()
    same = make_table(completed, ["ghost"])
    assert "sphstudy_commit" not in same and same.attrs["sphstudy_commit"] == completed.sphstudy_commit.iloc[0]
    completed.loc[completed.ghost, "sphstudy_commit"] = "0123abc+dirty"
    mixed = make_table(completed, ["ghost"])
    assert "sphstudy_commit" not in mixed.attrs
    assert str(mixed.sphstudy_commit.sel(ghost=True).values) == "0123abc+dirty"
    assert str(mixed.sphstudy_commit.sel(ghost=False).values) == completed.sphstudy_commit.iloc[0]


def test_cases_off_the_grid_give_a_list_table(runs_folder):
    """Three cases on the axes ghost and dt do not fill their 2 x 2 product: one dimension, case."""
    runs = load_runs(runs_folder)
    table = make_table(runs, ["ghost", "dt"])
    assert dict(table.centre_error.sizes) == {"case": 3, "time": 3}
    assert case_axes(table) == ["ghost", "dt"]
    failed = table.sel(case=runs.case[runs.status == "unstable"].iloc[0])
    assert str(failed.status.values) == "unstable" and float(failed.dt) == 0.25
    assert failed.centre_error.isnull().all() and str(failed.reason.values) == "dt too large"
    frame = final_rows(table, ["case", *OUTCOME_COLUMNS, "integrator"])
    outcomes = dict(zip(frame.case, outcome(frame)))
    assert outcomes[str(failed.case.values)] == "unstable" and set(frame.integrator) == {"euler"}
    assert {outcomes[name] for name in runs.case[runs.status == "completed"]} <= {"accurate", "stable"}


def test_values_at_each_cases_own_end_time():
    values = xr.DataArray([[1.0, 2.0, np.nan], [3.0, 4.0, 5.0], [np.nan, np.nan, np.nan]],
                          dims=("case", "time"), coords={"time": [1.0, 8.0, 30.0]})
    np.testing.assert_array_equal(at_t_end(values), [2.0, 5.0, np.nan])


def test_csv_rows_only_at_each_cases_own_times(runs_folder, tmp_path):
    """The failure record has 3 output times, the completed cases 2: the table's union has 3, the
    CSV only each case's own (no rows of empty errors at times a case never wrote)."""
    runs = load_runs(runs_folder)
    table = make_table(runs, ["ghost", "dt"])
    write_table(table, tmp_path / "errors.nc", csv=tmp_path / "errors.csv")
    rows = pd.read_csv(tmp_path / "errors.csv")
    assert len(rows) == len(runs) == 2 * 2 + 3
    assert set(zip(rows.case, rows.time)) == set(zip(runs.case, runs.time))


@pytest.mark.parametrize("overshoot, error, expected", [
    (89.0, 0.5, "overshoot"), (0.5, 0.5, "accurate"), (0.5, 3.0, "stable"), (2.0, 3.0, "overshoot"),
])
def test_outcome_of_a_completed_run_that_overshoots(overshoot, error, expected):
    """Ti = 100, Tb = 0: leaving the band by more than OVERSHOOT_ABOVE (1 %) of 100 degC is an
    overshoot, whatever the error at t_end."""
    frame = pd.DataFrame({"status": ["completed"], "max_abs_error": [error],
                          "max_overshoot": [overshoot], "band_low": [0.0], "band_high": [100.0]})
    from sphstudy.study.drawing import OUTCOME_STYLE

    assert outcome(frame).tolist() == [expected] and expected in OUTCOME_STYLE


def test_a_failed_table_write_leaves_none_of_its_files(runs_folder, tmp_path, monkeypatch):
    """The table, its rows and its optimum are written all or none (a full disk at the CSV)."""
    import errno

    table = make_table(load_runs(runs_folder), ["ghost", "dt"])

    def full_disk(self, path, **kwargs):
        Path(path).write_text("partial")
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(pd.DataFrame, "to_csv", full_disk)
    with pytest.raises(OSError):
        write_table(table, tmp_path / "errors.nc", csv=tmp_path / "errors.csv")
    assert list(tmp_path.iterdir()) == []
