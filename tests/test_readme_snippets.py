"""The README's pandas snippets run on studies of their own kind and answer what they say: the
plate study's best h/dx per n and ghost setting, the cellular study's error per scheme and Pe
(every method's rows, though each leaves out the settings it does not use)."""
import contextlib
import io
import re
from pathlib import Path

import pytest

import sphstudy
from sphstudy import run_case, write_case
from sphstudy.study.configs import load_study
from sphstudy.study.table import build_table, write_table

README = Path(__file__).resolve().parents[1] / "README.md"


def snippets():
    """The python blocks of the README's section on pandas."""
    text = README.read_text()
    section = text[text.index("## Reading results in pandas"):]
    section = section[:section.index("\n## ", 4)]
    return re.findall(r"```python\n(.*?)```", section, re.S)


def _study(folder, config):
    study = load_study(config)
    for case in study.cases:
        write_case(run_case(case), folder / "cases" / f"{case.name()}.nc")
    write_table(build_table(study, folder / "cases"), folder / "errors.nc")


def _printed(code, replacements):
    for old, new in replacements.items():
        code = code.replace(old, str(new))
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(code, {"sphstudy": sphstudy})  # the first block's import, as a reader has it
    return out.getvalue()


@pytest.mark.slow
def test_the_plate_snippet_names_the_best_h_per_n_and_ghost(tmp_path):
    _study(tmp_path, {"name": "study", "grid": {"n": [11], "h_over_dx": [1.2, 1.3], "ghost": [False, True]},
                      "fixed": {"t_end": 8.0, "times": [1.0, 4.0, 8.0]}})
    printed = _printed(snippets()[0], {'"results/study/cases"': repr(str(tmp_path / "cases")),
                                       '"results/study"': repr(str(tmp_path))})
    assert "h_opt_grid" in printed or "ghost" in printed
    rows = [line.split() for line in printed.splitlines() if re.match(r"\s*\d+\s+11\s", line)]
    assert sorted(row[2] for row in rows) == ["False", "True"]  # one best h/dx per ghost setting


@pytest.mark.slow
def test_the_cellular_snippet_keeps_every_methods_rows(tmp_path):
    fixed = {"scene": "cellular", "n": 32, "alpha": 0.01, "t_end": 1.0, "times": [0.5, 1.0]}
    _study(tmp_path, {"name": "cellular", "fixed": fixed, "cases": [
        {"method": "sph"}, {"method": "sph", "remesh_every": 10}, {"method": "fd", "advection": "weno5"},
        {"method": "spectral"}]})
    printed = _printed(snippets()[1], {'"results/cellular/cases"': repr(str(tmp_path / "cases"))})
    for method in ("sph", "fd", "spectral"):
        assert re.search(rf"^{method}\b", printed, re.M), printed
    errors = [line for line in printed.splitlines()[2:] if re.search(r"\s\d+\.\d+(e-?\d+)?$", line)]
    assert len(errors) == 4, printed  # one error per case, under the two header lines
