"""Study configs (sphstudy.study.configs): ranges, the shipped configs, typos, extra cases, both YAML
versions, and planning without the table's libraries."""
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from sphstudy.study.configs import ConfigError, expand_range, load_study

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = ROOT / "params" / "schema.yaml"


def test_range_gives_the_decimals_written():
    values = expand_range(0.80, 2.00, 0.01)
    assert len(values) == 121 and values[0] == 0.8 and values[-1] == 2.0
    assert values[1] == 0.81 and values[48] == 1.28  # not 0.8100000000000001
    assert all(v == float(f"{v:.2f}") for v in values)
    assert expand_range(21, 81, 20) == [21, 41, 61, 81]
    assert all(type(v) is int for v in expand_range(21, 81, 20))
    assert expand_range(0.8, 1.0, 0.15) == [0.8, 0.95]  # stop included only when reached


def test_default_configs_name_the_paper_grids():
    default = load_study(ROOT / "params" / "study.yaml", schema=SCHEMA)
    assert len(default.cases) == 13 * 2 * 3 and default.axes == ("n", "h_over_dx", "ghost")
    assert {c.h_over_dx for c in default.cases} == {0.8, 0.9, 1.0, 1.1, 1.2, 1.25, 1.28, 1.3, 1.4,
                                                   1.5, 1.6, 1.8, 2.0}
    assert all(c.integrator == "euler" and c.dt == 0.001 and c.times == (1.0, 4.0, 8.0)
               for c in default.cases)
    assert "plate_n41_h1.28_ghost1" in {c.name() for c in default.cases}
    fine = load_study(ROOT / "params" / "fine.yaml", schema=SCHEMA)
    assert len(fine.cases) == 121 * 2 and {c.n for c in fine.cases} == {41}
    assert {c.name() for c in fine.cases} >= {"plate_n41_h0.81_ghost0", "plate_n41_h1.99_ghost1"}


@pytest.mark.parametrize("old, new, words", [
    ("  h_over_dx:", "  h_over_dxx:", ["grid", "'h_over_dxx'", "did you mean h_over_dx"]),
    ("n: [21, 41, 81]", "n: [21, -3, 81]", ["n = -3", ">= 3"]),
    ("dt: 0.001", "dt: 1e-3", ["fixed/dt", "'1e-3'", "1.0e-3"]),  # PyYAML reads 1e-3 as text
])
def test_typos_stop_with_one_line_naming_the_parameter(old, new, words):
    text = (ROOT / "params" / "study.yaml").read_text()
    assert old in text
    with pytest.raises(ConfigError) as caught:
        load_study(yaml.safe_load(text.replace(old, new)), schema=SCHEMA)
    message = str(caught.value)
    assert "\n" not in message and all(word in message for word in words), message


def test_extra_cases_keep_their_notes_and_add_axes():
    config = {"name": "x", "fixed": {"t_end": 1.0, "dt": 0.01},
              "cases": [{"n": 11, "expect": "completed", "note": "small"}, {"n": 21, "dt": 0.02}]}
    s = load_study(config, schema=SCHEMA)
    assert [c.n for c in s.cases] == [11, 21] and s.axes == ("n", "dt")
    assert s.notes == {s.cases[0].name(): {"expect": "completed", "note": "small"}}
    with pytest.raises(ConfigError, match=r"^cases\[1\]: dt = -1"):
        load_study({**config, "cases": [{"n": 11}, {"dt": -1}]})


@pytest.mark.parametrize("config", sorted(p.name for p in (ROOT / "params").glob("*.yaml")
                                          if p.name != "schema.yaml"))
def test_every_shipped_config_reads_alike_in_both_yaml_versions(config):
    """The strict loader takes every config of params/ (and so does Snakemake's YAML 1.1)."""
    assert load_study(ROOT / "params" / config, schema=SCHEMA).cases


def test_planning_a_study_imports_none_of_the_tables_libraries():
    """The Snakefile plans with sphstudy.study.configs and sphstudy.study.figures: reading the default config
    (and every figure's files) loads neither xarray, pandas nor matplotlib."""
    script = ("import sys\nfrom sphstudy.study import configs, figures\n"
              f"study = configs.load_study({str(ROOT / 'params' / 'study.yaml')!r}, schema={str(SCHEMA)!r})\n"
              "figures.figure_files(study.figures, study.times)\n"
              "print(len(study.cases), *sorted({'xarray', 'pandas', 'matplotlib'} & set(sys.modules)))")
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    assert result.stdout.split() == ["78"]


def test_optimise_asks_for_a_grid_over_h_over_dx():
    base = {"name": "x", "fixed": {"t_end": 1.0, "dt": 0.01}, "figures": []}
    refined = load_study({**base, "grid": {"h_over_dx": [1.0, 1.3], "n": [11]},
                                  "optimise": True}, schema=SCHEMA)
    assert refined.optimise and not load_study({**base, "grid": {"n": [11]}}).optimise
    with pytest.raises(ConfigError, match="optimise: true needs a grid over h_over_dx"):
        load_study({**base, "grid": {"n": [11, 21]}, "optimise": True}, schema=SCHEMA)
    with pytest.raises(ConfigError, match="optimise"):
        load_study({**base, "grid": {"h_over_dx": [1.0, 1.3]}, "optimise": "yes"}, schema=SCHEMA)


def test_a_grid_with_extra_cases_keeps_its_axes_and_figures():
    """The issue's config: params/study.yaml with one extra case appended."""
    config = yaml.safe_load((ROOT / "params" / "study.yaml").read_text())
    config["cases"] = [{"n": 161, "h_over_dx": 1.25, "ghost": True}]
    s = load_study(config, schema=SCHEMA)
    assert len(s.cases) == 79 and len(s.grid) == 78
    assert s.grid_axes == ("n", "h_over_dx", "ghost") and "fig3_error_vs_h" in s.figures
    extra, = (c for c in s.cases if c.name() not in s.grid)
    assert extra.n == 161
    # an extra case that is also a grid point adds nothing beside the grid
    config["cases"] = [{"n": 41, "h_over_dx": 1.28, "ghost": True}]
    same = load_study(config, schema=SCHEMA)
    assert len(same.cases) == 78 and same.grid == () and same.grid_axes == same.axes


def test_the_table_of_a_grid_with_extra_cases(tmp_path):
    import pandas as pd
    import xarray as xr

    from sphstudy.running import batch
    from sphstudy.cli import main

    (tmp_path / "c.yaml").write_text(
        "name: mixed\ngrid: {n: [11], h_over_dx: [1.0, 1.3], ghost: [false, true]}\n"
        "fixed: {dt: 0.01, t_end: 0.5, times: [0.5]}\nfigures: [fig3_error_vs_h]\n"
        "cases: [{n: 11, h_over_dx: 1.25, ghost: true, integrator: rk4}]\n")
    s = load_study(tmp_path / "c.yaml", schema=SCHEMA)
    cases = tmp_path / "cases"
    assert batch.run([cases / f"{c.name()}.nc" for c in s.cases]) == 0
    assert main(["table", str(tmp_path / "c.yaml"), "--cases", str(cases), "-o", str(tmp_path / "errors.nc"),
                 "--csv", str(tmp_path / "errors.csv")]) == 0
    with xr.open_dataset(tmp_path / "errors.nc") as table:
        assert dict(table.centre_error.sizes) == {"n": 1, "h_over_dx": 2, "ghost": 2, "time": 1}
    rows = pd.read_csv(tmp_path / "errors.csv")
    assert sorted(rows.case) == sorted(c.name() for c in s.cases)
    assert main(["figures", str(tmp_path / "errors.nc"), "--cases", str(cases), "-o", str(tmp_path),
                 "--only", "fig3_error_vs_h"]) == 0
    assert (tmp_path / "fig3_error_vs_h.png").read_bytes()[:4] == b"\x89PNG"


def test_the_config_example_of_docs_study_md_loads():
    text = (ROOT / "docs" / "study.md").read_text()
    example = text.split("## Config format", 1)[1].split("```yaml\n", 1)[1].split("```", 1)[0]
    s = load_study(yaml.safe_load(example), schema=SCHEMA)
    assert s.grid_axes == ("n", "h_over_dx", "ghost") and len(s.grid) == 78 and len(s.cases) == 79
    assert set(s.figures) == {"fig3_error_vs_h", "contours", "timing", "speed_vs_error"}
