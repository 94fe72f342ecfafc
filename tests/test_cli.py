"""The command line and the files it writes: round trip, refusals, atomic writes, numba's cache."""
import json
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from sphstudy import Case, read_case, run_case, solve, write_case
from sphstudy.cli import main
from sphstudy.files.netcdf import CHECKSUM


@pytest.mark.slow
def test_cli_round_trip_matches_library(tmp_path):
    out = tmp_path / "one.nc"
    args = ["run", "--n", "21", "--h-over-dx", "1.28", "--ghost", "--t-end", "4", "-o", str(out)]
    assert main(args) == 0
    expected = run_case(Case(n=21, h_over_dx=1.28, ghost=True, t_end=4.0))
    with xr.open_dataset(out) as ds:
        np.testing.assert_array_equal(ds.T.values, expected.T.values)
        assert list(ds.time.values) == [1.0, 4.0]
        assert ds.attrs["ghost"] == 1 and ds.attrs["h_over_dx"] == 1.28
        assert ds.attrs["sphstudy_version"] and ds.attrs["numba_version"]
        assert ds.T.attrs["units"] == "degree_Celsius" and ds.x.attrs["units"] == "cm"


def test_cli_args_reproduce_the_case():
    from sphstudy.cli import case_from_args, parser

    from sphstudy.cases.names import cli_args

    case = Case(n=31, h_over_dx=1.1, ghost=False, integrator="rk4", times=(0.5, 2.0), t_end=3.0)
    assert case_from_args(parser().parse_args(["run", *cli_args(case)])) == case


@pytest.mark.parametrize("bad", [["--n", "2"], ["--dt", "0.0007"], ["--kernel", "gauss"]])
def test_bad_input_one_line_exit_2_no_file(tmp_path, bad):
    out = tmp_path / "x.nc"
    result = subprocess.run([sys.executable, "-m", "sphstudy", "run", *bad, "-o", str(out)],
                            capture_output=True, text=True)
    assert result.returncode == 2
    assert len(result.stderr.strip().splitlines()) == 1 and "Traceback" not in result.stderr
    assert not out.exists()


def test_written_case_reads_back_as_its_dataset(tmp_path):
    """Our netCDF4 writer against xarray's reader: the file gives back exactly ``to_xarray()``."""
    data = solve(Case(n=11, h_over_dx=1.5, t_end=4.0))  # two times: netCDF gives one back as a scalar
    read = read_case(write_case(data, tmp_path / "case.nc"))
    assert len(read.attrs.pop(CHECKSUM)) == 64  # the one attribute added by the write
    xr.testing.assert_identical(read, data.to_xarray())
    assert set(read.coords) == {"time", "x", "y", "x_position", "y_position"}


@pytest.mark.parametrize("kind", ["case data", "xarray dataset"])
def test_interrupted_write_leaves_no_file(tmp_path, monkeypatch, kind):
    data = solve(Case(n=11, t_end=1.0))
    if kind == "xarray dataset":
        data = data.to_xarray()
    target = tmp_path / "case.nc"

    def broken(self, path, **kwargs):
        open(path, "wb").write(b"partial")
        raise KeyboardInterrupt

    monkeypatch.setattr(type(data), "to_netcdf" if kind == "xarray dataset" else "write_netcdf", broken)
    with pytest.raises(KeyboardInterrupt):
        write_case(data, target)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_a_run_imports_neither_xarray_nor_pandas(tmp_path):
    """A study job's start-up stays lean (benchmarks/job_overhead.py): the run path writes with
    netCDF4 and leaves the study's libraries unimported."""
    out = str(tmp_path / "c.nc")
    script = ("import sys, sphstudy.cli\n"
              f"sphstudy.cli.main(['run', '--n', '11', '--t-end', '1', '-q', '-o', {out!r}])\n"
              "study = ('xarray', 'pandas', 'matplotlib', 'jsonschema')\n"
              "print(sorted(m for m in study if m in sys.modules))")
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "[]" and (tmp_path / "c.nc").exists()


def test_module_command_prints_its_summary_and_exits_0(tmp_path):
    """``python -m sphstudy`` ends without the interpreter's teardown: its output must still arrive."""
    out = tmp_path / "c.nc"
    result = subprocess.run([sys.executable, "-m", "sphstudy", "run", "--n", "11", "--t-end", "1",
                             "-o", str(out)], capture_output=True, text=True)
    assert result.returncode == 0 and f"written to {out}" in result.stdout
    assert read_case(out).attrs["status"] == "completed"


@pytest.mark.slow
def test_second_process_loads_numba_cache():
    """A fresh process runs a case without compiling any hot loop (all from the on-disk cache)."""
    script = (
        "import json, sphstudy\n"
        "from sphstudy.stepping import loops\nfrom sphstudy.sph import neighbours\n"
        "sphstudy.run_case(sphstudy.Case(n=11, t_end=1.0))\n"
        "funcs = [loops.euler, neighbours.bin_points, neighbours._search]\n"
        "print(json.dumps([[sum(f.stats.cache_hits.values()), sum(f.stats.cache_misses.values())]"
        " for f in funcs]))\n"
    )
    for _ in range(2):
        result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    stats = json.loads(result.stdout.strip().splitlines()[-1])
    assert all(hits >= 1 and misses == 0 for hits, misses in stats), stats


def test_numba_cache_folder_follows_every_jitted_source(tmp_path, monkeypatch):
    """An edit of a callee (spmv.py) must not leave its callers' cached code in use."""
    import shutil
    from pathlib import Path

    import sphstudy
    from sphstudy.common.jit_cache import JITTED_MODULES, cache_dir

    for name in JITTED_MODULES:
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(Path(sphstudy.__file__).parent / name, tmp_path / name)
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    before = cache_dir(tmp_path)
    with open(tmp_path / "sph" / "spmv.py", "a") as handle:
        handle.write("# edited\n")
    after = cache_dir(tmp_path)
    assert before != after and before.parent == after.parent == tmp_path / "__pycache__"
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "elsewhere"))
    assert cache_dir(tmp_path).parent == tmp_path / "elsewhere"


@pytest.mark.slow
def test_a_refusal_names_the_flag_that_allows_it(tmp_path, capsys):
    """The solver's refusal, printed by sphstudy run, names --allow-unstable (not the parameter)."""
    out = tmp_path / "x.nc"
    assert main(["run", "--n", "21", "--h-over-dx", "1", "--dt", "0.1", "--t-end", "1",
                 "--times", "0.5", "-o", str(out)]) == 3
    err = capsys.readouterr().err
    assert "--allow-unstable" in err and "allow_unstable" not in err and not out.exists()
