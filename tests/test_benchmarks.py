"""Every benchmark imports and runs: its ``--tiny`` run (seconds; numbers that measure nothing)
writes each of its tables, header and rows, into a temporary folder, never into docs/measured."""
import importlib
from pathlib import Path

import numba
import pytest

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


@pytest.fixture
def benchmark(monkeypatch):
    """``benchmark(name)``: the module benchmarks/<name>.py, imported as its command imports it
    (its folder first on sys.path); numba's thread count, which some benchmarks set, is restored."""
    monkeypatch.syspath_prepend(str(BENCHMARKS))
    threads = numba.get_num_threads()
    yield importlib.import_module
    numba.set_num_threads(threads)


def table_rows(text):
    """The rows of the markdown tables in ``text`` (the lines under each table's |---| line)."""
    rows, inside = [], False
    for line in text.splitlines():
        inside = line.startswith("|") and (inside or line.startswith("|---"))
        if inside and not line.startswith("|---"):
            rows.append(line)
    return rows


FINDINGS = ["lattice_factor", "optimum", "fd_vs_sph", "kernels", "varying_h_untuned"]
# (benchmark, options besides --tiny and --out-dir, {table file: its least markdown rows, or the
# lines of a plain-text table it must hold}); the slowest take tens of seconds on two busy cores,
# those that start processes (a dgemm child, busy processes beside, snakemake) are marked so.
RUNS = [
    pytest.param("couette_exact", [], {"couette_exact.md": 9}, id="couette_exact"),
    pytest.param("compile_cost", [], {"compile_cost.md": 10}, marks=[pytest.mark.slow, pytest.mark.process],
                 id="compile_cost"),
    pytest.param("findings", ["--only", "lattice_factor"], {"lattice_factor.md": 14}, id="findings-formula"),
    pytest.param("solver_speed", [], {"solver_speed.md": ("ours (stencil + CSR, numba):", "scipy.sparse CSR loop:",
                                                         "operator build", "interactions per second")},
                 id="solver_speed"),
    pytest.param("findings", ["--only", *FINDINGS[1:], "--jobs", "1"],
                 {"optimum.md": 15, "fd_vs_sph.md": 6, "kernels.md": 14, "varying_h_untuned.md": 2},
                 marks=pytest.mark.slow, id="findings-runs"),
    pytest.param("consistent", [], {"consistent.md": 8 + 4 + 8}, marks=pytest.mark.slow, id="consistent"),
    pytest.param("couette", [], {"couette.md": 5}, marks=pytest.mark.slow, id="couette"),
    pytest.param("moving_step", [], {"moving_step.md": 3 + 2 + 6 + 2}, id="moving_step"),
    pytest.param("couette_accurate", [], {"couette_accurate.md": 3}, id="couette_accurate"),
    pytest.param("spectral", [], {"spectral.md": 2}, id="spectral"),
    pytest.param("periodic_step", [], {"periodic_step.md": 4 + 4}, id="periodic_step"),
    pytest.param("remedies", [], {"remedies.md": 6 + 2 * 3 + 3 + 3}, id="remedies"),
    pytest.param("cellular", [], {"cellular.md": 10}, marks=pytest.mark.slow, id="cellular"),
    pytest.param("scenes", [], {"scenes.md": ("convective_speed (params", "disk_speed (params", "fd  ",
                                              "sph consistent")}, marks=pytest.mark.slow, id="scenes"),
    pytest.param("varying_h", ["--jobs", "1"], {"varying_h.md": 4 + 4}, marks=pytest.mark.slow, id="varying_h"),
    pytest.param("stepping", [], {"stepping.md": ("ours/scipy", "jittered particles", "exponent of time per step")},
                 marks=[pytest.mark.slow, pytest.mark.process], id="stepping"),
    pytest.param("threads", [], {"threads.md": 2}, marks=[pytest.mark.slow, pytest.mark.process], id="threads"),
    pytest.param("study_wall", [], {"study_wall.md": 6 + 1}, marks=[pytest.mark.slow, pytest.mark.process],
                 id="study_wall"),
    pytest.param("test_tiers", [], {"test_tiers.md": 2}, marks=pytest.mark.process, id="test_tiers"),
]


@pytest.mark.parametrize("name, options, tables", RUNS)
def test_a_tiny_run_writes_its_tables(benchmark, tmp_path, name, options, tables):
    benchmark(name).main(["--tiny", "--out-dir", str(tmp_path), *options])
    assert sorted(path.name for path in tmp_path.glob("*.md")) == sorted(tables)
    for table, rows in tables.items():
        text = (tmp_path / table).read_text()
        assert text.startswith("# ") and f"Written by `python benchmarks/{name}.py" in text, text[:300]
        if isinstance(rows, int):
            assert len(table_rows(text)) >= rows, text
        else:
            assert all(row in text for row in rows), text


def test_a_tiny_run_must_name_its_folder(benchmark, capsys):
    """Without --out-dir a tiny run would write docs/measured: refused before it runs."""
    with pytest.raises(SystemExit) as stop:
        benchmark("couette_exact").main(["--tiny"])
    assert stop.value.code == 2 and "--out-dir" in capsys.readouterr().err
