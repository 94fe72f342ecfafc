"""A setting a case does not use is absent from the study's tables, CSVs and labels, as its case
name leaves it out (``Case.uses``): fd's Laplacian, h/dx, ghosts and kernel, a fixed dt's
dt_fraction; and a grid keeps its dimensions."""
import math

import pandas as pd
import pytest

from sphstudy import Case, load_runs, run_case, write_case
from sphstudy.study.configs import load_study
from sphstudy.study.analysis import scheme_label, speed_frame
from sphstudy.study.drawing import _distinguishing, _label
from sphstudy.study.table import build_table, load_table, make_table, write_table

TINY = {"n": 11, "t_end": 0.02, "dt": 0.01, "times": (0.01, 0.02)}


@pytest.fixture(scope="module")
def mixed(tmp_path_factory):
    """A list study of SPH (two Laplacians) and fd cases, its files, table and CSV."""
    folder = tmp_path_factory.mktemp("mixed")
    config = {"name": "mixed", "fixed": TINY, "cases": [
        {"laplacian": "brookshaw"}, {"laplacian": "consistent", "h_over_dx": 1.5},
        {"method": "fd", "ghost": False}]}
    study = load_study(config)
    for case in study.cases:
        write_case(run_case(case), folder / "cases" / f"{case.name()}.nc")
    table = build_table(study, folder / "cases")
    write_table(table, folder / "errors.nc", csv=folder / "errors.csv")
    return folder, study


def _absent(value):
    return value is None or value == "" or (isinstance(value, float) and math.isnan(value))


def test_runs_leave_out_what_a_case_does_not_use(mixed):
    folder, study = mixed
    runs = load_runs(folder / "cases").drop_duplicates("case").set_index("method")
    for name in ("laplacian", "h_over_dx", "ghost", "kernel", "dt_fraction", "advection"):
        assert _absent(runs.loc["fd", name]), name
    sph = runs.loc["sph"]
    assert set(sph.laplacian) == {"brookshaw", "consistent"}
    assert set(sph.h_over_dx) == {1.28, 1.5} and set(sph.kernel) == {"cubic_spline"}
    assert sph.dt_fraction.isna().all()  # dt is given, not auto: used by no case
    assert runs.loc["fd", "n"] == 11 and runs.loc["fd", "integrator"] == "euler"


def test_table_and_csv_leave_it_out(mixed):
    folder, study = mixed
    table = load_table(folder)
    fd = table.sel(case=[c.name() for c in study.cases if c.method == "fd"][0])
    assert str(fd.laplacian.values) == "" and math.isnan(float(fd.h_over_dx))
    assert str(fd.ghost.values) == ""
    sph = table.sel(case=study.cases[0].name())
    assert str(sph.laplacian.values) == "brookshaw" and float(sph.h_over_dx) == 1.28
    assert str(sph.ghost.values) == "true"
    # a setting common to the cases that use it is an attribute; one no case uses is none
    assert table.attrs["kernel"] == "cubic_spline" and "dt_fraction" not in table.attrs
    csv = pd.read_csv(folder / "errors.csv").set_index("method")
    assert csv.loc["fd", ["laplacian", "h_over_dx"]].isna().all().all()
    assert set(csv.loc["sph", "laplacian"]) == {"brookshaw", "consistent"}


def test_figure_csv_and_labels_leave_it_out(mixed):
    folder, _ = mixed
    table = load_table(folder)
    frame = speed_frame(table).set_index("method")
    assert math.isnan(frame.loc["fd", "h_over_dx"]) and _absent(frame.loc["fd", "laplacian"])
    rows = speed_frame(table)
    fd = rows[rows.method == "fd"].iloc[0]
    label = _label({name: fd[name] for name in ("method", "laplacian", "h_over_dx", "ghost")})
    assert label == "method = fd"
    labels = dict(zip(rows.method, _distinguishing(rows, ["method", "laplacian", "h_over_dx"])))
    assert "laplacian" not in labels["fd"] and "h_over_dx" not in labels["fd"]


def test_scheme_label_of_a_case_without_remedies():
    """An SPH case on a scene that does not disorder its particles has no remeshing setting."""
    row = pd.DataFrame([{"method": "sph", "laplacian": "brookshaw", "advection": math.nan,
                         "remesh_every": math.nan, "shifting": math.nan}]).iloc[0]
    assert scheme_label(row) == "SPH brookshaw"


def test_a_grid_keeps_its_dimensions(tmp_path):
    """A grid over method with a one-valued axis fd does not use stays a grid (fd sits at that
    axis' default); its CSV rows still leave the setting out."""
    study = load_study({"name": "grid", "fixed": TINY,
                        "grid": {"method": ["sph", "fd"], "ghost": [False]}})
    for case in study.cases:
        write_case(run_case(case), tmp_path / "cases" / f"{case.name()}.nc")
    table = build_table(study, tmp_path / "cases")
    assert set(table.centre_error.dims) == {"method", "ghost", "time"}
    assert list(table.ghost.values) == [False]
    write_table(table, tmp_path / "errors.nc", csv=tmp_path / "errors.csv")
    csv = pd.read_csv(tmp_path / "errors.csv").set_index("method")
    assert csv.loc["fd", "ghost"].isna().all() and not csv.loc["sph", "ghost"].isna().any()
    again = make_table(load_runs(tmp_path / "cases"), study.axes)
    assert set(again.centre_error.dims) == {"method", "ghost", "time"}
