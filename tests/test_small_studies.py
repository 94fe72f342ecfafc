"""Studies of one case, of only refused or only unstable cases, or of one ghost setting: each
finishes with its table and the figures it can draw, and an image and a log line for each it
cannot, saying why."""
import io

import pytest

from sphstudy.running import batch
from sphstudy import load_table
from sphstudy.study.configs import load_study
from sphstudy.study.figures import FIGURES
from sphstudy.study.analysis import timing_frame
from sphstudy.study.drawing import make_figures
from sphstudy.study.table import TABLE_TITLE, build_table, write_table
from snakemake_runs import snakemake

# The figures of a plate study over h_over_dx and ghost.
PLATE_FIGURES = [name for name, figure in FIGURES.items()
                 if set(figure.needs) <= {"h_over_dx", "ghost"} and figure.moving is not True]


def study_table(tmp_path, config):
    """The table of the study ``config`` (a dict) with its cases run by a batch, written to and
    read back from its netCDF file as the figures job reads it; and the folder of its case files."""
    the_study = load_study(config)
    cases = tmp_path / "cases"
    batch.run([cases / f"{case.name()}.nc" for case in the_study.cases], log=io.StringIO())
    write_table(build_table(the_study, cases), tmp_path / "errors.nc")
    return load_table(tmp_path / "errors.nc"), cases


def draw_all(tmp_path, table, cases, names):
    """make_figures of ``names``; {figure name: why it was not drawn} from its log."""
    log = io.StringIO()
    written = make_figures(table, names, cases, tmp_path / "figures", log=log)
    for path in written:
        assert path.is_file() and path.stat().st_size > 0
        if path.suffix == ".png":
            assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    return dict(line.split(": not drawn: ") for line in log.getvalue().splitlines())


def test_the_table_of_one_case_is_a_study_table(tmp_path):
    table, cases = study_table(tmp_path, {"name": "one", "grid": {"n": [11]},
                                          "fixed": {"t_end": 0.01, "times": [0.01]}})
    assert table.attrs["title"] == TABLE_TITLE and table.case.size == 1
    (case,) = load_study({"name": "one", "grid": {"n": [11]}, "fixed": {"t_end": 0.01, "times": [0.01]}}).cases
    assert str(table.case.values.ravel()[0]) == case.name()
    assert not draw_all(tmp_path, table, cases, ["speed_vs_error", "stability_map", "error_vs_time"])


@pytest.mark.parametrize("fixed, status", [
    ({"dt": 1.0, "t_end": 2.0, "times": [1.0, 2.0]}, "refused"),  # above the Euler limit
    pytest.param({"dt": 1.0, "t_end": 20.0, "times": [10.0, 20.0], "allow_unstable": True}, "unstable",
                 marks=pytest.mark.slow),  # 20 s of stepping: the refused study keeps the quick tier's
])
def test_a_study_of_only_failed_cases_draws_what_it_can_and_says_what_it_cannot(tmp_path, fixed, status):
    config = {"name": status, "grid": {"n": [11], "h_over_dx": [1.0, 1.3], "ghost": [False, True]},
              "fixed": fixed}
    table, cases = study_table(tmp_path, config)
    assert set(table.status.values.ravel()) == {status}
    missing = draw_all(tmp_path, table, cases, PLATE_FIGURES)
    # The stability map shows every outcome, and the lattice factor its own theory: both drawn.
    assert set(missing) == set(PLATE_FIGURES) - {"stability_map", "lattice_factor"}
    assert all("completed" in why for why in missing.values())


def test_timing_of_a_grid_with_ghosts_only_compares_what_it_has(tmp_path):
    config = {"name": "ghosts", "grid": {"n": [11], "h_over_dx": [1.0, 1.3], "ghost": [True]},
              "fixed": {"dt": 0.01, "t_end": 0.5, "times": [0.5]}}
    table, cases = study_table(tmp_path, config)
    frame = timing_frame(table)
    measured = frame[frame.source == "measured here"]
    assert list(measured.configuration) == ["ghosts at h_opt"] and list(measured.ghost) == [True]
    final = table.centre_error.isel(time=-1).squeeze()
    best = min((1.0, 1.3), key=lambda h: abs(float(final.sel(h_over_dx=h))))
    assert float(measured.h_over_dx.iloc[0]) == best and measured.status.iloc[0] == "completed"
    assert not draw_all(tmp_path, table, cases, ["timing", "fig3_error_vs_h", "contours"])


@pytest.mark.slow
def test_a_study_of_one_case_finishes_through_snakemake(tmp_path):
    (tmp_path / "one.yaml").write_text("name: one\ngrid: {n: [11]}\nfixed: {t_end: 0.01, times: [0.01]}\n")
    snakemake(tmp_path, "-j2", "--configfile", "one.yaml")
    out = tmp_path / "results" / "one"
    assert load_table(out).attrs["title"] == TABLE_TITLE
    for name in load_study(tmp_path / "one.yaml").figures:
        for file in FIGURES[name].files:
            assert (out / file).is_file()
