"""The figure registry (sphstudy.study.figures) and the figures' data and drawing (sphstudy.study.drawing)."""
from pathlib import Path

import matplotlib.colors
import matplotlib.text
import numpy as np
import pandas as pd
import pytest
import xarray as xr
import yaml

from sphstudy import CaseError, load_runs, load_table, write_case
from sphstudy.study.configs import load_study
from sphstudy.study.figures import FIGURES, figure_files
from sphstudy.study.grid_optimum import optimum_frame, with_optimum
from sphstudy.study.analysis import MEASURED, speed_frame, timing_frame
from sphstudy.study.table import build_table, make_table, write_table

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = ROOT / "params" / "schema.yaml"


def test_schema_lists_the_figures_the_package_makes():
    """The schema's names are the registry's; each registered figure is drawn by the drawing function
    of its name and has a report caption, and no caption or drawing is left without a figure."""
    from sphstudy.study import drawing

    schema = yaml.safe_load(SCHEMA.read_text())
    assert tuple(schema["properties"]["figures"]["items"]["enum"]) == tuple(FIGURES)
    assert tuple(figure_files(FIGURES, [1.0])) == tuple(FIGURES)
    assert all(name == figure.name and callable(getattr(drawing, name)) for name, figure in FIGURES.items())
    captions = {path.stem for path in (ROOT / "report").glob("*.rst")}
    assert captions == {*FIGURES, "workflow", "errors", "optimum", "h_opt"}


def test_files_of_a_figure_per_output_time():
    files = figure_files(["contours", "timing"], [0.5, 1.0, 8.0])
    assert files == {"contours": ["contours_t0.5.png", "contours_t1.png", "contours_t8.png"],
                     "timing": ["timing.csv", "timing.png"]}


def test_list_table_figures(runs_folder, tmp_path):
    from sphstudy.study import drawing

    table = make_table(load_runs(runs_folder), ["ghost", "dt"])
    written = drawing.make_figures(table, ["speed_vs_error", "stability_map", "error_vs_time"], None, tmp_path)
    assert [p.name for p in written] == ["speed_vs_error.csv", "speed_vs_error.png", "stability_map.png",
                                         "error_vs_time.png"]
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in written if p.suffix == ".png")
    with pytest.raises(CaseError, match="fig3_error_vs_h needs a grid over h_over_dx"):
        drawing.make_figures(table, ["fig3_error_vs_h"], None, tmp_path)


def test_pareto_front_keeps_only_undominated_cases():
    """Errors 1, 2, 3, 4 with times 5, 6, 1, 1: (1, 5) and (3, 1) are on the front; (2, 6) is beaten
    by (1, 5) on both counts and (4, 1) by (3, 1) on error at equal time."""
    table = xr.Dataset(
        {"max_abs_error": (("case", "time"), [[1.0], [2.0], [3.0], [4.0]]),
         "solve_seconds": ("case", [5.0, 6.0, 1.0, 1.0]),
         "dt_used": ("case", [0.001] * 4),
         "status": ("case", ["completed"] * 4)},
        coords={"case": ["a", "b", "c", "d"], "n": ("case", [21, 21, 41, 41]), "time": [8.0]})
    frame = speed_frame(table)
    assert set(frame.case[frame.pareto]) == {"a", "c"}


HSCAN = "name: hscan\ngrid:\n  h_over_dx: [1.2, 1.28]\nfixed: {n: 11, t_end: 0.01}\nfigures: []\n"


@pytest.mark.slow
def test_a_study_sweeping_only_h_over_dx_gives_its_optimum_and_figures(tmp_path, monkeypatch):
    """Issue 11's hscan config end to end: two tiny cases run, tabled, their optimum located (one
    grid minimum: the h/dx of smaller |centre error|), and the figures its grid allows drawn
    (Fig. 3 with one panel)."""
    from sphstudy.study import drawing
    from sphstudy import solve

    (tmp_path / "hscan.yaml").write_text(HSCAN)
    config = load_study(tmp_path / "hscan.yaml", schema=SCHEMA)
    assert config.axes == ("h_over_dx",) and config.figures == ()
    for case in config.cases:
        write_case(solve(case), tmp_path / "cases" / f"{case.name()}.nc")
    table = build_table(config, tmp_path / "cases")
    errors = {}
    for case in config.cases:
        with xr.open_dataset(tmp_path / "cases" / f"{case.name()}.nc") as ds:
            errors[case.h_over_dx] = abs(float(ds.centre_error[-1]))
    optimum = optimum_frame(table)
    best = optimum[optimum.kind == "grid minimum"]
    assert len(best) == 1 and best.h_over_dx.iloc[0] == min(errors, key=errors.get)
    assert best.centre_error.abs().iloc[0] == min(errors.values())
    write_table(table, tmp_path / "errors.nc", csv=tmp_path / "errors.csv",
                optimum=tmp_path / "optimum.csv")
    assert len(pd.read_csv(tmp_path / "optimum.csv")) == len(optimum)
    assert drawing.make_figures(table, [], None, tmp_path / "figs") == []
    names = ["fig3_error_vs_h", "speed_vs_error", "stability_map"]  # what a grid over h/dx allows
    written = drawing.make_figures(load_table(tmp_path), names, None, tmp_path / "figs")
    assert all(png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for png in written if png.suffix == ".png")
    assert [p.name for p in written] == [f for name in names for f in FIGURES[name].files]
    # The refined optimum: its zero crossings drawn on Fig. 3 at their h/dx, its minimum not.
    pd.DataFrame({"kind": ["zero crossing", "max error minimum"], "h_over_dx": [1.234, 1.25]}).to_csv(
        tmp_path / "h_opt.csv", index=False)
    drawn = []
    monkeypatch.setattr(drawing, "_save", lambda fig, path: drawn.append(fig))
    drawing.make_figures(load_table(tmp_path), ["fig3_error_vs_h"], None, tmp_path / "figs",
                       tmp_path / "h_opt.csv")
    points = {(tuple(line.get_xdata()), tuple(line.get_ydata())) for ax in drawn[0].axes for line in ax.lines}
    assert ((1.234,), (0.0,)) in points and not any(1.25 in x for x, _ in points)


@pytest.mark.parametrize("seconds", [None, [[4.0, 5.0], [6.0, 7.0]]])
def test_timing_takes_the_whole_case_time_from_the_table(seconds):
    """case_seconds per case, NaN in a table of files without it; the quoted rows keep theirs."""
    h = [1.0, 1.28]
    table = xr.Dataset(
        {"centre_error": (("h_over_dx", "ghost", "time"), [[[0.5], [0.3]], [[0.2], [0.1]]]),
         "max_abs_error": (("h_over_dx", "ghost", "time"), [[[1.0], [1.0]], [[1.0], [1.0]]]),
         "solve_seconds": (("h_over_dx", "ghost"), [[1.0, 1.0], [1.0, 1.0]]),
         "build_seconds": (("h_over_dx", "ghost"), [[0.1, 0.1], [0.1, 0.1]]),
         "case": (("h_over_dx", "ghost"), [["a", "b"], ["c", "d"]]),
         "status": (("h_over_dx", "ghost"), [["completed"] * 2] * 2)},
        coords={"h_over_dx": h, "ghost": [False, True], "time": [1.0]})
    if seconds is not None:
        table["case_seconds"] = (("h_over_dx", "ghost"), seconds)
    frame = timing_frame(with_optimum(table))
    measured = frame[frame.source == MEASURED].set_index("case")
    assert list(measured.index) == ["d", "c", "a"]  # optimum 1.28 with and without ghosts, then h/dx 1
    if seconds is None:
        assert measured.case_seconds.isna().all()
    else:
        assert measured.case_seconds.tolist() == [7.0, 6.0, 4.0]
    assert set(frame.case_seconds[frame.source != MEASURED]) == {31.82, 23.53, 87.0}


@pytest.mark.parametrize("scene, ghosts", [("convective_plate", "[true]"),
                                           pytest.param("disk", "[false, true]", marks=pytest.mark.slow)])
def test_each_scene_runs_through_the_table_and_figures(tmp_path, scene, ghosts):
    """A tiny grid on each new scene: its case files make a table and the paper's figures; a ghost
    axis of one value leaves the contours' other panels named, not a failure. The disk's fields are
    NaN outside the circle and the table's errors finite."""
    from sphstudy.study import drawing
    from sphstudy import solve

    (tmp_path / "s.yaml").write_text(
        f"name: s\ngrid:\n  h_over_dx: [1.2, 1.28]\n  ghost: {ghosts}\n"
        f"fixed: {{scene: {scene}, n: 11, dt: 0.01, t_end: 1.0, times: [1.0]}}\nfigures: []\n")
    config = load_study(tmp_path / "s.yaml", schema=SCHEMA)
    for case in config.cases:
        write_case(solve(case), tmp_path / "cases" / f"{case.name()}.nc")
    table = build_table(config, tmp_path / "cases")
    assert bool(table.max_abs_error.notnull().all()) and float(table.max_abs_error.max()) < 50.0
    names = ["fig3_error_vs_h", "contours", "speed_vs_error"]
    written = drawing.make_figures(table, names, tmp_path / "cases", tmp_path / "figs")
    assert [p.name for p in written] == ["fig3_error_vs_h.png", "contours_t1.png", "speed_vs_error.csv",
                                         "speed_vs_error.png"]
    with xr.open_dataset(tmp_path / "cases" / f"{config.cases[0].name()}.nc") as ds:
        empty = ds.T.isnull().isel(time=0).values
    assert empty.any() == (scene == "disk") and not empty[5, 5]


def _scan(errors, ghosts=(False, True), scene="plate", n=11):
    """A table of one scan over h/dx (``errors``: {h/dx: centre error, or a list per ghost}), one
    output time, every case completed, its optimum added: the figures' data without running any."""
    from sphstudy.cases.case import Case

    h = sorted(errors)
    values = [[list(np.atleast_1d(errors[x]))[k] for k, _ in enumerate(ghosts)] for x in h]
    shape = (len(h), len(ghosts))
    table = xr.Dataset(
        {"centre_error": (("h_over_dx", "ghost", "time"), np.array(values, float)[..., None]),
         "max_abs_error": (("h_over_dx", "ghost", "time"), np.abs(np.array(values, float))[..., None] + 0.1),
         "solve_seconds": (("h_over_dx", "ghost"), np.ones(shape)),
         "build_seconds": (("h_over_dx", "ghost"), np.full(shape, 0.1)),
         "case": (("h_over_dx", "ghost"), [[Case(scene=scene, n=n, h_over_dx=x, ghost=g).name()
                                            for g in ghosts] for x in h]),
         "status": (("h_over_dx", "ghost"), np.full(shape, "completed"))},
        coords={"h_over_dx": h, "ghost": list(ghosts), "time": [1.0]},
        attrs={"scene": scene, "method": "sph", "kernel": "cubic_spline", "n": n})
    return with_optimum(table)


def _drawn(monkeypatch, function, *args, **kwargs):
    """The matplotlib Figures ``function`` of sphstudy.study.drawing builds, drawn but not saved."""
    from sphstudy.study import drawing

    figures = []
    monkeypatch.setattr(drawing, "_save", lambda fig, path: (fig.canvas.draw(), figures.append(fig)))
    getattr(drawing, function)(*args, **kwargs)
    return figures


def test_lattice_factor_twin_axes_share_their_zero(monkeypatch, tmp_path):
    """The right axis (S - 1, symlog) maps 0 to the display height of the left axis' drawn zero line."""
    errors = {0.8: -8.0, 1.0: 0.6, 1.2: -0.5, 1.4: 0.8, 1.6: -0.4, 2.0: -0.1}
    (fig,) = _drawn(monkeypatch, "lattice_factor", _scan(errors, ghosts=(True,)), [tmp_path / "l.png"])
    left, right = fig.axes
    zeros = [axis.transData.transform((1.0, 0.0))[1] for axis in (left, right)]
    assert zeros[0] == pytest.approx(zeros[1], abs=0.5)
    assert right.get_ylim()[0] < 0.0 < right.get_ylim()[1]


def _paper_lines(ax):
    from sphstudy.study.drawing import PAPER_H_OPT

    return [line for line in ax.lines if list(line.get_xdata()) == [PAPER_H_OPT, PAPER_H_OPT]]


@pytest.mark.parametrize("scene, drawn", [("plate", True), ("disk", False)])
def test_fig3_draws_the_papers_optimum_on_the_papers_scene_only(monkeypatch, tmp_path, scene, drawn):
    errors = {1.0: [-2.0, 3.0], 1.2: [-0.5, 0.4], 1.3: [0.2, -0.1], 1.5: [1.5, -2.0]}
    (fig,) = _drawn(monkeypatch, "fig3_error_vs_h", _scan(errors, scene=scene), [tmp_path / "f.png"])
    assert all(bool(_paper_lines(ax)) == drawn for ax in fig.axes)
    labels = [text.get_text() for legend in fig.legends for text in legend.get_texts()]
    assert any("paper's optimum" in label for label in labels) == drawn


@pytest.mark.parametrize("near, linthresh", [(0.12, 0.2), (0.04, 0.05), (0.7, 1.0), (30.0, 1.0)])
def test_fig3_linear_range_follows_the_error_near_the_optimum(monkeypatch, tmp_path, near, linthresh):
    """Errors within +-``near`` around the optimum (and 9 % far from it): the symlog axis is linear
    over the largest of them, rounded up to 1, 2 or 5 times a power of ten, at most 1 %."""
    errors = {0.8: 9.0, 1.1: -near, 1.15: 0.3 * near, 1.2: 0.01 * near, 1.25: -0.5 * near, 1.6: -4.0}
    (fig,) = _drawn(monkeypatch, "fig3_error_vs_h", _scan({h: [e, e] for h, e in errors.items()}),
                    [tmp_path / "f.png"])
    for ax in fig.axes:
        assert ax.get_yscale() == "symlog"
        assert ax.yaxis.get_transform().linthresh == pytest.approx(linthresh)
    assert f"+-{linthresh:g} %" in fig.axes[0].get_ylabel()


def test_fig3_refined_crossings_stand_apart_from_the_data_points(monkeypatch, tmp_path):
    """On a dense scan the refined crossings are bigger than the data's dots, of another marker,
    with a dark edge."""
    h = np.round(np.arange(1.0, 1.5, 0.01), 2)
    table = _scan({x: [0.1 * (x - 1.23), 0.2 * (x - 1.26)] for x in h})
    pd.DataFrame({"kind": ["zero crossing"] * 2, "ghost": [False, True], "h_over_dx": [1.231, 1.262],
                  "xtol": [1e-3] * 2}).to_csv(tmp_path / "h_opt.csv", index=False)
    (fig,) = _drawn(monkeypatch, "fig3_error_vs_h", table, [tmp_path / "f.png"], tmp_path / "h_opt.csv")
    for ax in fig.axes:
        data = [line for line in ax.lines if len(line.get_xdata()) == h.size]
        refined = [line for line in ax.lines if list(line.get_xdata()) in ([1.231], [1.262])]
        assert len(data) == 1 and len(refined) == 1
        assert refined[0].get_marker() != data[0].get_marker()
        assert refined[0].get_markersize() >= 2 * data[0].get_markersize()
        assert matplotlib.colors.to_rgba(refined[0].get_markeredgecolor()) == (0.0, 0.0, 0.0, 1.0)


def _fake_case(name):
    """A case file's fields for the contours: a 5 x 5 plate cooling, exact and SPH a little apart."""
    x = np.linspace(0.0, 10.0, 5)
    bump = np.outer(np.sin(np.pi * x / 10), np.sin(np.pi * x / 10))
    return xr.Dataset({"T": (("time", "y", "x"), [95 * bump]), "T_exact": (("time", "y", "x"), [96 * bump]),
                       "centre_error": ("time", [1.0]), "max_abs_error": ("time", [1.0])},
                      coords={"time": [1.0], "x": x, "y": x}, attrs={"status": "completed", "name": name})


@pytest.mark.parametrize("ghosts, errors, titles", [
    ((False, True), {1.0: [0.9, 0.5], 1.2: [0.3, 0.1], 1.4: [0.6, 0.4]},
     ["SPH with ghosts, h/dx = 1.2 (optimum)", "SPH without ghosts, h/dx = 1.2",
      "conventional SPH: h/dx = 1, no ghosts"]),
    ((False, True), {1.0: [0.9, 0.5], 1.2: [0.3, 0.3], 1.4: [0.6, 0.1]},
     ["SPH with ghosts, h/dx = 1.4 (smallest error of the scan, at its end)",
      "SPH without ghosts, h/dx = 1.4", "conventional SPH: h/dx = 1, no ghosts"]),
    ((True,), {1.2: 0.3, 1.28: 0.1, 1.4: 0.2}, ["SPH with ghosts, h/dx = 1.28 (optimum)"]),
])
def test_contours_name_the_optimum_only_inside_the_scan_and_leave_out_missing_panels(
        monkeypatch, tmp_path, ghosts, errors, titles):
    """A grid optimum at the end of the scanned h/dx is called the scan's smallest error, not an
    optimum; panels whose case the grid lacks (no ghost = false here) are not drawn, only named."""
    from sphstudy.study import drawing

    monkeypatch.setattr(drawing, "read_named_case", lambda path: _fake_case(Path(path).stem))
    (fig,) = _drawn(monkeypatch, "contours", _scan(errors, ghosts=ghosts), [tmp_path / "c.png"], tmp_path)
    assert [ax.get_title().replace("\n", " ") for ax in fig.axes] == titles
    assert ("not in the grid" in fig.get_suptitle()) == (len(titles) < 3)


def test_timing_takes_each_ghost_settings_own_optimum():
    """With ghosts the smallest error is at h/dx 1.2, without at 1.4: "no ghosts at h_opt" is the
    case without ghosts at 1.4, not at the with-ghost optimum 1.2."""
    table = _scan({1.0: [0.9, 0.5], 1.2: [0.6, 0.05], 1.4: [0.1, 0.3]})
    frame = timing_frame(table)
    measured = frame[frame.source == MEASURED].set_index("configuration")
    assert measured.loc["ghosts at h_opt"][["ghost", "h_over_dx"]].tolist() == [True, 1.2]
    assert measured.loc["no ghosts at h_opt"][["ghost", "h_over_dx"]].tolist() == [False, 1.4]
    assert measured.loc["no ghosts at h_opt", "centre_error"] == 0.1
    assert measured.loc["conventional (h/dx = 1, no ghosts)"][["ghost", "h_over_dx"]].tolist() == [False, 1.0]


@pytest.mark.parametrize("count, front", [(121, "few"), (121, "all"), (3, "all")])
def test_speed_vs_error_labels_the_front_only_and_at_most_30(monkeypatch, tmp_path, count, front):
    """A dense scan (2 x 121 cases, params/fine.yaml's size): only Pareto-front points carry an h/dx
    label, and never more than 30; a small front is labelled whole."""
    from sphstudy.study import drawing

    h = np.round(np.linspace(0.8, 2.0, count), 3)
    table = _scan({x: [1.0 + abs(x - 1.3), 0.5 + abs(x - 1.25)] for x in h})
    # "all": faster for every larger error, so the whole of one ghost setting is on the front.
    seconds = 1.0 / table.max_abs_error.isel(time=-1) if front == "all" else 1.0 + 0.0 * table.solve_seconds
    table["solve_seconds"] = seconds.transpose("h_over_dx", "ghost")
    (fig,) = _drawn(monkeypatch, "speed_vs_error", table, [tmp_path / "s.csv", tmp_path / "s.png"])
    frame = pd.read_csv(tmp_path / "s.csv")
    labels = [text for text in fig.axes[0].texts if isinstance(text, matplotlib.text.Annotation)]
    assert 0 < len(labels) == min(frame.pareto.sum(), drawing.MAX_LABELS)
    on_front = {(row.max_abs_error, row.solve_seconds) for row in frame[frame.pareto].itertuples()}
    assert all(tuple(label.xy) in on_front for label in labels)
