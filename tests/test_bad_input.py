"""Every bad input gives one line naming the parameter (as the interface spells it) and the value,
exit status 2 on the command line, no traceback, and no file written or changed; all before any
computing (issue 11)."""
import errno
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from sphstudy import Case, CaseError
from sphstudy.cases import cost
from sphstudy.cli import CANNOT_WRITE, main
from sphstudy.study.configs import ConfigError, load_study
from sphstudy.study.strict_yaml import StrictLoader
from sphstudy.files.netcdf import CaseData, write_case
from sphstudy.study.table import (TABLE_TITLE, StudyFileError, build_table, load_runs, load_table,
                            read_runs)

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = ROOT / "params" / "schema.yaml"
SENTINEL = b"an earlier result\n"


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    """An empty working folder holding one earlier file; yields a check that nothing changed."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "earlier.txt").write_bytes(SENTINEL)
    before = sorted(p.name for p in tmp_path.iterdir())

    def unchanged():
        assert sorted(p.name for p in tmp_path.iterdir()) == before
        assert (tmp_path / "earlier.txt").read_bytes() == SENTINEL

    return unchanged


def one_line(text, words):
    """Assert ``text`` is one line, no traceback, holding every word."""
    lines = text.strip().splitlines()
    assert len(lines) == 1, text
    assert "Traceback" not in text and all(word in lines[0] for word in words), (text, words)


# (options of sphstudy run, words the message must hold: the option and the value)
RUN = [
    (["--n", "2"], ["--n", "2", ">= 3"]),
    (["--n", "4.5"], ["--n", "4.5"]),
    (["--n", "abc"], ["--n", "abc"]),
    (["--n", "1e3"], ["--n", "1e3"]),
    (["--h-over-dx", "0.5"], ["--h-over-dx", "0.5", "(0.5, 8]", "support"]),
    (["--h-over-dx", "0.3"], ["--h-over-dx", "0.3"]),
    (["--h-over-dx", "9"], ["--h-over-dx", "9"]),
    (["--h-over-dx", "nan"], ["--h-over-dx", "nan"]),
    (["--h-over-dx", "-1"], ["--h-over-dx", "-1"]),
    (["--dt", "1e-300"], ["--dt", "1e-300", "steps"]),
    (["--dt", "1e-9"], ["--dt", "1e-09", "1e+08", "--allow-large"]),
    (["--dt", "0"], ["--dt", "0"]),
    (["--dt", "-0.001"], ["--dt", "-0.001"]),
    (["--dt", "inf"], ["--dt", "inf"]),
    (["--dt", "0.0007"], ["--times", "0.0007"]),
    (["--dt", "fast"], ["--dt", "fast", "auto"]),
    (["--dt", "accurate"], ["--dt", "accurate", "--dt auto"]),
    (["--t-end", "1e308"], ["--t-end", "1e+308"]),
    (["--t-end", "0"], ["--t-end", "0"]),
    (["--t-end", "-1"], ["--t-end", "-1"]),
    (["--t-end", "1e-300", "--dt", "1e-300"], ["--t-end", "1e-300", "series"]),
    (["--alpha", "1e-300"], ["--alpha", "1e-300", "[1e-08, 1e+08]"]),
    (["--alpha", "1e9"], ["--alpha", "1000000000.0"]),
    (["--alpha", "0"], ["--alpha", "0"]),
    (["--L", "1e-300", "--H", "1e-300"], ["--L", "1e-300", "[1e-06, 1e+06]"]),
    (["--L", "1e7"], ["--L", "10000000.0"]),
    (["--H", "3.3"], ["--H", "3.3", "multiple"]),
    (["--H", "0"], ["--H", "0"]),
    (["--threads", "0"], ["--threads", "'0'", ">= 1"]),
    (["--threads", "-1"], ["--threads", "'-1'"]),
    (["--threads", "1.5"], ["--threads", "'1.5'"]),
    (["--jitter", "0.1", "--seed", str(2**80)], ["--seed", str(2**80), "2**63"]),
    (["--jitter", "0.1", "--seed", "-1"], ["--seed", "-1"]),
    (["--seed", "3"], ["--seed", "3", "--jitter"]),
    (["--dt-fraction", "0.3"], ["--dt-fraction", "0.3", "--dt auto"]),
    (["--dt", "auto", "--dt-fraction", "0"], ["--dt-fraction", "0"]),
    (["--dt", "auto", "--dt-fraction", "-1"], ["--dt-fraction", "-1"]),
    (["--dt", "auto", "--t-end", "1e300"], ["--dt", "auto", "1e+300"]),
    (["--method", "fd", "--ghost"], ["--ghost", "--no-ghost", "--method sph"]),  # given, so refused
    (["--method", "fd", "--no-ghost", "--h-over-dx", "1.5"], ["--h-over-dx", "1.5"]),
    (["--method", "fd", "--no-ghost", "--jitter", "0.1"], ["--jitter", "0.1"]),
    (["--method", "fem"], ["--method", "fem"]),
    (["--kernel", "gauss"], ["--kernel", "gauss"]),
    (["--integrator", "rk5"], ["--integrator", "rk5"]),
    (["--laplacian", "x"], ["--laplacian", "'x'"]),
    (["--scene", "sphere"], ["--scene", "sphere"]),
    (["--times", "9"], ["--times", "9"]),
    (["--times", "-1"], ["--times", "-1"]),
    (["--times", "1.0005"], ["--times", "1.0005"]),
    (["--times", "true"], ["--times", "true"]),
    (["--Ti", "0"], ["--Ti", "0"]),
    (["--Ti", "1e308"], ["--Ti", "1e+308"]),
    (["--Tb", "-1e308"], ["--Tb", "-1e+308"]),
    (["--Tb", "nan"], ["--Tb", "nan"]),
    (["--Tb", "-1e3", "--n", "2"], ["--n", "2"]),  # -1e3 is a value, not an option
    (["--jitter", "0.5"], ["--jitter", "0.5"]),
    (["--jitter", "-0.1"], ["--jitter", "-0.1"]),
    (["--h_over_dx", "1.2"], ["--h_over_dx", "did you mean --h-over-dx"]),
    (["--ghosts"], ["--ghosts", "did you mean --ghost"]),
    (["--t_end", "4"], ["--t_end", "did you mean --t-end"]),
    (["--allow-unstable=yes"], ["--allow-unstable", "yes"]),
    (["-o", ""], ["-o", "''", "empty"]),
    (["-o", "."], ["-o", "folder"]),
    (["-o", "earlier.txt/x.nc"], ["-o", "earlier.txt is a file"]),
    (["-o", "earlier.txt/deeper/x.nc"], ["-o", "earlier.txt is a file"]),
    (["-o", "x" * 300 + ".nc"], ["-o", "303 bytes", "255"]),
    (["--record-failure", "--n", "2"], ["--n", "2"]),
]


@pytest.mark.parametrize("options, words", RUN, ids=[" ".join(o)[:40] for o, _ in RUN])
def test_bad_run_option(workdir, capsys, options, words):
    assert main(["run", *options]) == 2
    captured = capsys.readouterr()
    one_line(captured.err, ["sphstudy run", *words])
    assert captured.out == ""
    workdir()


def test_a_default_file_name_too_long_is_refused_before_computing(workdir, capsys):
    """No -o: the name comes from the case; its times can make it longer than a file name can be
    (the Case refuses it, naming the option that makes it long)."""
    times = [str(k * 0.001) for k in range(1, 200)]
    assert main(["run", "--times", *times]) == 2
    one_line(capsys.readouterr().err, ["--times", "bytes"])
    workdir()


def test_a_folder_without_write_permission_is_refused_before_computing(workdir, capsys, monkeypatch):
    """os.access stands in for a read-only folder (the tests may run as root, who may write)."""
    import sphstudy.cli

    monkeypatch.setattr(sphstudy.cli.os, "access", lambda path, mode: False)
    assert main(["run", "-o", "sub/x.nc"]) == 2
    one_line(capsys.readouterr().err, ["-o sub/x.nc", "cannot write in .", "permission denied"])
    workdir()


@pytest.mark.parametrize("error", [OSError(errno.ENOSPC, os.strerror(errno.ENOSPC)),
                                   RuntimeError("NetCDF: HDF error")])
def test_a_failed_write_is_one_line_and_leaves_nothing(workdir, capsys, monkeypatch, error):
    """A full disk found while writing (after computing): one line, its own status, no file and no
    folder made for it left behind. The solve is replaced: only the write matters here."""
    import sphstudy.running.solver

    def full_disk(self, path):
        Path(path).write_bytes(b"partial")
        raise error

    monkeypatch.setattr(sphstudy.running.solver, "solve", lambda case, progress=None: CaseData({}, {}, {}))
    monkeypatch.setattr(CaseData, "write_netcdf", full_disk)
    assert main(["run", "-o", "new/folder/out.nc"]) == CANNOT_WRITE
    one_line(capsys.readouterr().err, ["sphstudy run: cannot write new/folder/out.nc",
                                       getattr(error, "strerror", None) or str(error)])
    workdir()


@pytest.mark.parametrize("options, words", [
    (["--Tb", "-1e3", "--n", "2"], ["--n", "2"]),
    (["--h_over_dx", "1.2"], ["did you mean --h-over-dx"]),
    (["--threads", "0"], ["--threads"]),
    (["-o", "."], ["-o", "folder"]),
])
def test_bad_input_through_the_module_command(workdir, tmp_path, options, words):
    result = subprocess.run([sys.executable, "-m", "sphstudy", "run", *options], cwd=tmp_path,
                            capture_output=True, text=True,
                            env={**os.environ, "PYTHONPATH": str(ROOT / "src")})
    assert result.returncode == 2 and result.stdout == ""
    one_line(result.stderr, words)
    workdir()


# -- Case() ----------------------------------------------------------------------------------------

CASES = [
    ({"n": "21"}, "n", "'21'"), ({"n": np.int64(2)}, "n", "2"), ({"n": 21.0}, "n", "21.0"),
    ({"h_over_dx": True}, "h_over_dx", "True"), ({"h_over_dx": "1.28"}, "h_over_dx", "'1.28'"),
    ({"dt": True}, "dt", "True"), ({"t_end": "8"}, "t_end", "'8'"), ({"L": True}, "L", "True"),
    ({"alpha": "1"}, "alpha", "'1'"), ({"Ti": True}, "Ti", "True"), ({"Tb": "0"}, "Tb", "'0'"),
    ({"jitter": True}, "jitter", "True"), ({"seed": True}, "seed", "True"),
    ({"jitter": 0.1, "seed": 1.5}, "seed", "1.5"), ({"jitter": 0.1, "seed": 2**63}, "seed", str(2**63)),
    ({"dt": "auto", "dt_fraction": "0.5"}, "dt_fraction", "'0.5'"),
    ({"times": ("0.5", "1")}, "times", "'0.5'"), ({"times": (True,)}, "times", "True"),
    ({"times": (1.0, "2")}, "times", "'2'"), ({"times": (np.bool_(True),)}, "times", "True"),
    ({"times": "1"}, "times", "'1'"), ({"allow_large": "yes"}, "allow_large", "'yes'"),
    ({"allow_large": 2}, "allow_large", "2"), ({"kernel": 1}, "kernel", "1"),
    ({"dt_fraction": 0.9}, "dt_fraction", "0.9"),
    ({"dt": 0.001, "t_end": 1e308}, "dt", "1e+308"),
    ({"alpha": 1e-300}, "alpha", "1e-300"),
]


@pytest.mark.parametrize("changes, parameter, value", CASES)
def test_bad_case_parameter(workdir, changes, parameter, value):
    with pytest.raises(CaseError) as caught:
        Case(**changes)
    one_line(str(caught.value), [parameter, value])
    assert str(caught.value).startswith(parameter) and caught.value.parameter == parameter
    workdir()


def test_the_smallest_h_over_dx_comes_from_the_kernel_support():
    """h/dx just above 1 / support_factor reaches the four nearest sites; at it, none."""
    from sphstudy.sph.kernels import KERNELS

    smallest = 1.0 / KERNELS["cubic_spline"].support_factor
    assert Case(h_over_dx=smallest * (1 + 1e-9)).h_over_dx > smallest
    with pytest.raises(CaseError, match=rf"^h_over_dx = {smallest!r}"):
        Case(h_over_dx=smallest)


def test_allow_large_lets_a_large_case_through_and_leaves_its_name():
    """The refusal's flag works, and it changes no result, so no name."""
    many = {"dt": 1e-6, "t_end": 200.0}  # 2e8 steps
    with pytest.raises(CaseError, match="allow_large: true"):
        Case(**many)
    assert Case(**many, allow_large=True).name() == "plate_n41_h1.28_ghost1_dt0.000001_t_end200"


def test_a_case_too_large_for_this_machine_is_refused_where_it_runs_not_where_it_is_planned():
    """A config planned on a cluster's login node is not refused for that node's memory: the Case is
    made, and the solver refuses it before building anything, with a failure record."""
    from sphstudy.running.solver import RunFailure, solve

    case = Case(n=20000)  # about 4e8 particles x 21 neighbours x 56 bytes: far over any node here
    assert cost.memory_estimate(case) > 400e9 > cost.physical_memory()
    with pytest.raises(RunFailure, match="allow_large") as refused:
        solve(case)
    assert refused.value.record.attrs["status"] == "refused"
    assert cost.memory_refusal(case.replace(allow_large=True)) is None


# -- configs ---------------------------------------------------------------------------------------

GOOD = "name: x\ngrid:\n  n: [11, 21]\nfixed: {t_end: 0.01}\nfigures: []\n"
CONFIGS = [
    ("name: x\nname: y\ngrid: {n: [11]}\n", ["line 2", "duplicate key 'name'", "line 1"]),
    ("name: x\nfixed: {t_end: 1.0}\ngrid: {n: [11]}\nfixed: {t_end: 2.0}\n", ["line 4", "'fixed'"]),
    ("name: x\ngrid:\n  n: [11]\n  n: [21]\n", ["line 4", "duplicate key 'n'"]),
    ("name: x\ncases:\n  - {n: 11, n: 21}\n", ["line 3", "duplicate key 'n'"]),
    ("name: x\ngrid:\n  n: [021, 041]\n", ["line 3", "021", "17", "21"]),
    ("name: x\ngrid: {n: [08]}\n", ["08", "'08'", "8"]),
    ("name: x\ngrid: {n: [11]}\nfixed: {t_end: 1:00}\n", ["line 3", "1:00", "60"]),
    ("name: x\ngrid: {n: [11]}\nfixed: {t_end: 1:30.5}\n", ["1:30.5", "90.5"]),
    ("name: x\ngrid: {n: [11]}\nfixed: {ghost: yes}\n", ["yes", "True", "'yes'"]),
    ("name: x\ngrid: {n: [11]}\nfixed: {ghost: no}\n", ["no", "False"]),
    ("name: x\ngrid: {n: [11]}\nfixed: {ghost: on}\n", ["on", "True"]),
    ("name: x\ngrid: {n: [11]}\nfixed: {ghost: Off}\n", ["Off", "False"]),
    ("name: x\ngrid: {n: [1_1]}\n", ["1_1", "11"]),
    ("name: x\ngrid: {n: [0o13]}\n", ["0o13", "11"]),
    ("name: x\ngrid: {n: [11]}\nfixed: {dt: 1e-3}\n", ["1e-3", "'1e-3'", "0.001"]),
    ("name: x\ngrid: {n: [11]}\nfixed: {dt: 1.0e3}\n", ["1.0e3", "1000.0"]),
    ("{}\n", ["name"]),
    ("", ["config = None", "mapping"]),
    ("[1, 2]\n", ["config = [1, 2]", "mapping"]),
    ("name: x\n", ["config", "grid, grids or cases"]),
    ("name: x\ncases: []\n", ["no cases"]),
    ("name: x\ngrid: {n: []}\n", ["grid/n"]),
    ("name: x\ngrid: {n: ['21']}\n", ["grid/n/0", "'21'", "without quotes"]),
    ("name: x\ngrid: {n: [11]}\nfixed: {times: ['0.5', '1']}\n", ["fixed: times", "'0.5'"]),
    ("name: x\ngrid: {n: [11]}\nfixed: {t_end: 1.0, times: [true]}\n", ["fixed", "times", "True"]),
    ("name: x\ngrid: {ghost: [false, true]}\nfigures: [timing]\n", ["timing", "h_over_dx"]),
    ("name: x\ngrid: {h_over_dx: [1.2, 1.3]}\nfigures: [timing]\n", ["timing", "missing ghost"]),
    ("name: x\ngrid: {n: [11, 21]}\nfigures: [contours]\n", ["contours", "h_over_dx"]),
    ("name: x\ncases: [{h_over_dx: 1.2}, {h_over_dx: 1.3}, {n: 21}]\nfigures: [fig3_error_vs_h]\n",
     ["fig3_error_vs_h", "h_over_dx"]),
    ("name: x\ngrid: {n: [11]}\nfigures: [bogus]\n", ["figures/0", "bogus"]),
    ("name: x\ngrid: {n: [11]}\nfixed: {dt: 0.001, dt_fraction: 0.9}\n", ["fixed", "dt_fraction", "0.9"]),
    ("name: x\ngrid: {h_over_dx: [0.5, 1.2]}\n", ["grid", "h_over_dx = 0.5"]),
    ("name: x\ngrid: {n: [11]}\nfixed: {jitter: 0.1, seed: 1208925819614629174706176}\n",
     ["fixed", "seed", "1208925819614629174706176"]),
    ("name: x\ngrid: {n: [11]}\nfixed: {h_over_dxx: 1.2}\n", ["fixed", "'h_over_dxx'", "did you mean"]),
    ("name: x\ngrid: {n: [11]}\nfixed: {method: fd, ghost: true}\n", ["ghost = True", "method: sph", "ghost: false"]),
    ("name: cases\ngrid: {n: [11]}\n", ["name", "'cases'"]),
]

# Configs that Snakemake's own reading (YAML 1.1) takes, given the same one-line verdict by
# load_study on the file and by the Snakefile under `snakemake -n --configfile`
# (test_workflow.py runs each through Snakemake).
BOTH_WAYS = [
    ("name: x\nname: y\ngrid: {n: [11]}\n", ["line 2", "duplicate key 'name'"]),
    ("name: x\ngrid: {n: [021]}\n", ["line 2", "021", "17", "21"]),
    ("name: x\ngrid: {n: [11]}\nfixed: {t_end: 1:00}\n", ["line 3", "1:00", "60"]),
    ("name: x\ngrid: {n: [11]}\nfixed: {ghost: yes}\n", ["yes", "True"]),
    ("name: x\nfixd: {n: 11}\ngrid: {n: [11]}\n", ["'fixd'", "did you mean fixed"]),
    ("name: x\ngrid: {n: [11]}\noptimize: true\n", ["'optimize'", "did you mean optimise"]),
    ("name: x\n__use_yte__: true\ngrid: {n: [11]}\n", ["__use_yte__", "code"]),
    ('name: "nl\\n"\ngrid: {n: [11]}\n', ["name = 'nl\\n'", "folder name"]),
    ("name: x\ngrid: {n: {start: 11, stop: .inf, step: 10}}\n", ["grid/n/stop = inf", "finite"]),
    ("name: x\ngrid: {t_end: {start: 0.1, stop: 100, step: 1.0e-6}}\n", ["grid/t_end", "limit of 20000"]),
    ("name: x\ncases: [5]\n", ["cases", "5"]),
]
CONFIGS += BOTH_WAYS + [
    ("name: " + "x" * 300 + "\ngrid: {n: [11]}\n", ["name", "xxx"]),
    ("name: x\ngrid: null\n", ["grid = None"]),
    ("name: x\ngrid: {}\n", ["grid"]),
    ("name: x\ngrid: {n: 21}\n", ["grid/n = 21"]),
    ("name: x\nfixed: [1, 2]\ngrid: {n: [11]}\n", ["fixed = [1, 2]"]),
    ("name: x\ngrid: {n: {start: 11, stop: 21, step: 0}}\n", ["grid/n", "step", "0"]),
    ("name: x\ngrid: {n: [11]}\noptimise: 'false'\n", ["optimise = 'false'", "true or false"]),
    ("a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a, *a]\n"
     "c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b, *b]\nd: &d [*c, *c, *c, *c, *c, *c, *c, *c, *c, *c]\n"
     "e: &e [*d, *d, *d, *d, *d, *d, *d, *d, *d, *d]\nname: x\ngrid: {n: [11]}\nfixed: {times: *e}\n",
     ["more than 100000 values"]),
    ("name: x\ngrid: {n: [11], h_over_dx: [1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7, 1.8, 1.9],"
     " Ti: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10], Tb: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10],"
     " alpha: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10], t_end: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]}\n",
     ["100000 cases", "limit of 20000"]),
]


@pytest.mark.parametrize("data, words", [
    (b"\xff\xfen\x00a\x00m\x00e\x00", ["not UTF-8"]),  # UTF-16
    (b"\x89PNG\r\n\x1a\n\x00\x00", ["not UTF-8"]),
    (b"name: x\x00\n", ["binary"]),
    (b"name: [x\n", ["not YAML"]),
])
def test_a_config_that_is_not_yaml_text(workdir, tmp_path, data, words):
    (tmp_path / "config.yaml").write_bytes(data)
    with pytest.raises(ConfigError) as caught:
        load_study(tmp_path / "config.yaml", schema=SCHEMA)
    one_line(str(caught.value), words)
    (tmp_path / "config.yaml").unlink()
    workdir()


@pytest.mark.parametrize("text, words", CONFIGS, ids=[t.replace("\n", " ")[:50] for t, _ in CONFIGS])
def test_bad_config(workdir, tmp_path, text, words):
    (tmp_path / "config.yaml").write_text(text)
    with pytest.raises(ConfigError) as caught:
        load_study(tmp_path / "config.yaml", schema=SCHEMA)
    one_line(str(caught.value), words)
    (tmp_path / "config.yaml").unlink()
    workdir()


def test_empty_mapping_config_names_name_without_schema():
    with pytest.raises(ConfigError, match="no name"):
        load_study({})


@pytest.mark.parametrize("text, value", [
    ("n: 21", 21), ("dt: 1.0e-3", 0.001), ("dt: 0.001", 0.001), ("ghost: false", False),
    ("ghost: True", True), ("t_end: .5", 0.5), ("n: -3", -3), ("kernel: cubic_spline", "cubic_spline"),
    ("n: '021'", "021"), ("t_end: '1:00'", "1:00"), ("x: 0x1F", 31), ("x: ~", None), ("x: .inf", np.inf),
])
def test_strict_loader_keeps_what_both_yaml_versions_read_alike(text, value):
    import yaml

    assert list(yaml.load(text, Loader=StrictLoader).values()) == [value]


def test_the_issue_configs_stop_at_load(workdir, tmp_path):
    """The issue's examples: octal n, base-60 t_end, a duplicated fixed: all refused, not read as
    17 / 60 / the second section."""
    for text in ("name: x\ngrid: {n: [021, 041]}\n", "name: x\ngrid: {n: [11]}\nfixed: {t_end: 1:00}\n",
                 "name: x\nfixed: {n: 11}\ngrid: {h_over_dx: [1.2]}\nfixed: {n: 21}\n"):
        (tmp_path / "c.yaml").write_text(text)
        with pytest.raises(ConfigError, match="^config line"):
            load_study(tmp_path / "c.yaml")
    (tmp_path / "c.yaml").unlink()
    workdir()


# -- sphstudy table / figures --------------------------------------------------------------------

def _fake_table(path, **dims):
    """A file titled as a study table (no grid unless ``dims``), for the figure checks."""
    write_case(xr.Dataset({"centre_error": (("case", "time"), [[1.0]])},
                          coords={"case": ["a"], "time": [1.0]}, attrs={"title": TABLE_TITLE}), path)


@pytest.fixture
def files(tmp_path):
    """Beside the working folder: a config, a study table, a case-like file, an empty and a
    truncated netCDF, a foreign netCDF with a status attribute, an empty case folder."""
    folder = tmp_path / "inputs"
    (folder / "cases").mkdir(parents=True)
    (folder / "config.yaml").write_text(GOOD)
    _fake_table(folder / "errors.nc")
    xr.Dataset(attrs={"title": "sphstudy case plate_n11_h1.28_ghost1", "status": "completed"}).to_netcdf(
        folder / "case.nc")
    (folder / "empty.nc").write_bytes(b"")
    (folder / "truncated.nc").write_bytes((folder / "errors.nc").read_bytes()[:200])
    xr.Dataset({"v": ("x", [1.0])}, attrs={"status": "ok"}).to_netcdf(folder / "foreign.nc")
    (folder / "text.nc").write_text("not netcdf\n")
    work = tmp_path / "work"
    work.mkdir()
    return folder


COMMANDS = [
    (["table", "{f}/missing.yaml", "-o", "t.nc"], ["missing.yaml", "no such file"]),
    (["table", "{f}/config.yaml", "--cases", "{f}/cases", "-o", "t.nc"],
     ["2 of 2 case files missing", "plate_n11_h1.28_ghost1_t_end0.01.nc"]),
    (["table", "{f}/config.yaml", "--cases", "{f}/nowhere", "-o", "t.nc"], ["2 of 2", "missing"]),
    (["table", "{f}/config.yaml", "-o", ""], ["-o ''", "empty"]),
    (["table", "{f}/config.yaml", "-o", "."], ["-o .", "folder"]),
    (["table", "{f}/config.yaml", "-o", "t.nc", "--csv", "."], ["--csv .", "folder"]),
    (["table", "{f}/config.yaml", "-o", "t.nc", "--optimum", "earlier.txt/o.csv"],
     ["--optimum", "earlier.txt is a file"]),
    (["table", "{f}/config.yaml", "-o", "t.nc", "--bogus"], ["--bogus"]),
    (["figures", "{f}/missing.nc", "-o", "figs"], ["missing.nc", "no such file"]),
    (["figures", "{f}/case.nc", "-o", "figs"], ["case.nc", "not a sphstudy study table"]),
    (["figures", "{f}/empty.nc", "-o", "figs"], ["empty.nc", "not a readable netCDF file",
                                                 "rerun sphstudy table"]),
    (["figures", "{f}/truncated.nc", "-o", "figs"], ["truncated.nc", "truncated or empty"]),
    (["figures", "{f}/foreign.nc", "-o", "figs"], ["foreign.nc", "not a sphstudy study table"]),
    (["figures", "{f}/cases", "-o", "figs"], ["errors.nc", "no such file"]),
    (["figures", "{f}/errors.nc", "-o", "figs", "--only", "bogus"], ["unknown figure 'bogus'"]),
    (["figures", "{f}/errors.nc", "-o", "figs", "--only", "timing"], ["timing", "h_over_dx"]),
    (["figures", "{f}/errors.nc", "-o", "figs", "--only", "fig3_error_vs_h"], ["fig3_error_vs_h"]),
    (["figures", "{f}/errors.nc", "-o", "figs", "--benchmarks", "b"], ["--benchmarks"]),
    (["figures", "{f}/errors.nc", "-o", "earlier.txt"], ["-o earlier.txt", "is a file"]),
    (["figures", "{f}/errors.nc", "-o", "earlier.txt/figs"], ["earlier.txt is a file"]),
    (["figures", "{f}/errors.nc", "-o", ""], ["-o ''", "empty"]),
    (["tabel"], ["tabel"]),
]


@pytest.mark.parametrize("argv, words", COMMANDS, ids=[" ".join(a)[:45] for a, _ in COMMANDS])
def test_bad_study_command(files, capsys, monkeypatch, argv, words):
    work = files.parent / "work"
    monkeypatch.chdir(work)
    (work / "earlier.txt").write_bytes(SENTINEL)
    assert main([arg.replace("{f}", str(files)) for arg in argv]) == 2
    one_line(capsys.readouterr().err, words)
    assert [p.name for p in work.iterdir()] == ["earlier.txt"]
    assert (work / "earlier.txt").read_bytes() == SENTINEL


# -- readers ---------------------------------------------------------------------------------------

READERS = [
    (lambda f: load_runs(f / "nowhere"), ["nowhere", "no such folder"]),
    (lambda f: read_runs([f / "missing.nc"]), ["missing.nc", "no such file"]),
    (lambda f: read_runs([f / "empty.nc"]), ["empty.nc", "not a readable netCDF file",
                                                   "delete it and rerun its case"]),
    (lambda f: read_runs([f / "truncated.nc"]), ["truncated.nc", "truncated or empty"]),
    (lambda f: read_runs([f / "text.nc"]), ["text.nc", "not a readable netCDF"]),
    (lambda f: read_runs([f / "foreign.nc"]), ["foreign.nc", "not a sphstudy case file"]),
    (lambda f: read_runs([f / "errors.nc"]), ["errors.nc", "not a sphstudy case file"]),
    (lambda f: load_runs(f), ["not a", "nc"]),  # the folder holds the broken files
    (lambda f: load_table(f / "case.nc"), ["case.nc", "not a sphstudy study table",
                                                 "'sphstudy case plate_n11_h1.28_ghost1'"]),
    (lambda f: load_table(f / "empty.nc"), ["empty.nc", "not a readable netCDF"]),
    (lambda f: load_table(f / "foreign.nc"), ["foreign.nc", "not a sphstudy study table"]),
    (lambda f: load_table(f / "missing.nc"), ["missing.nc", "no such file"]),
    (lambda f: load_table(f / "cases"), ["cases/errors.nc", "no such file"]),
    (lambda f: build_table(load_study(f / "config.yaml"), f / "cases"),
     ["2 of 2 case files missing"]),
]


@pytest.mark.parametrize("read, words", READERS)
def test_bad_file_for_a_reader(files, read, words):
    before = {p: p.read_bytes() for p in files.iterdir() if p.is_file()}
    with pytest.raises(StudyFileError) as caught:
        read(files)
    one_line(str(caught.value), words)
    assert {p: p.read_bytes() for p in files.iterdir() if p.is_file()} == before


def test_a_broken_case_file_is_named_before_a_traceback(files):
    """A study whose case files exist but one is truncated: one line naming that file."""
    config = load_study(files / "config.yaml")
    for case in config.cases:
        (files / "cases" / f"{case.name()}.nc").write_bytes(b"\x89HDF\r\n\x1a\n")
    with pytest.raises(StudyFileError, match=rf"{config.cases[0].name()}.nc: not a readable"):
        build_table(config, files / "cases")
