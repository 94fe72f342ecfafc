"""Reruns that rerun only what changed, through Snakemake on tiny configs: a case added to a
config runs alone (its batch keeps its finished files), a deleted case file runs again, and a study
interrupted by Ctrl-C resumes without recomputing the files it had finished."""
import signal

import pytest
import xarray as xr

from sphstudy.running import batch
from sphstudy import load_table
from sphstudy.study.configs import load_study
from snakemake_runs import snakemake, stopped_snakemake
from test_workflow import FIRST, planned_jobs, planned_outputs


def _stamps(folder):
    """{file name: bytes} of the case files in ``folder``: a case run again differs (its date and
    timings are in its file). Snakemake touches every file of a batch that ran, so mtimes say
    nothing here."""
    return {path.name: path.read_bytes() for path in sorted(folder.glob("*.nc"))}


def _ran(log):
    """The case names a batch log says were solved (not kept)."""
    return [line.split("] ", 1)[1].split(":")[0] for line in log.read_text().splitlines()
            if line.startswith("[") and not line.startswith(("[warm", "[kept]"))]


@pytest.mark.slow
def test_a_new_case_runs_alone_and_a_deleted_case_file_runs_again(tmp_path):
    (tmp_path / "first.yaml").write_text(FIRST)
    snakemake(tmp_path, "-j2", "--configfile", "first.yaml")
    cases = tmp_path / "results" / "first" / "cases"
    log = tmp_path / "results" / "logs" / "first" / "batches" / "batch_0.log"
    before = _stamps(cases)
    assert len(before) == 4

    # One value more: the two new cases join the one batch, which runs them and keeps the others.
    (tmp_path / "first.yaml").write_text(FIRST.replace("[1.0, 1.3]", "[1.0, 1.3, 1.5]"))
    the_study = load_study(tmp_path / "first.yaml")
    assert list(batch.plan(the_study.cases)) == ["batch_0"]
    snakemake(tmp_path, "-j2", "--configfile", "first.yaml")
    after = _stamps(cases)
    assert {name: after[name] for name in before} == before and len(after) == 6
    new = sorted(c.name() for c in the_study.cases if f"{c.name()}.nc" not in before)
    assert sorted(_ran(log)) == new

    # A deleted case file: planned again (its batch, then the table), run, and nothing else rewritten.
    gone = sorted(before)[1]
    (cases / gone).unlink()
    planned = snakemake(tmp_path, "-n", "--configfile", "first.yaml")
    assert f"results/first/cases/{gone}" in planned_outputs(planned)["batch_0"]
    assert planned_jobs(planned) == {"batch_0": 1, "table": 1, "all": 1}
    snakemake(tmp_path, "-j2", "--configfile", "first.yaml")
    again = _stamps(cases)
    assert {name: again[name] for name in after if name != gone} == {
        name: stamp for name, stamp in after.items() if name != gone}
    assert _ran(log) == [gone.removesuffix(".nc")]
    with xr.open_dataset(cases / gone) as ds:
        assert ds.attrs["status"] == "completed"
    assert gone.removesuffix(".nc") in load_table(tmp_path / "results" / "first").case.values
    assert "Nothing to be done" in snakemake(tmp_path, "-n", "--configfile", "first.yaml").stdout


# One batch of six cases slow enough (n = 61 to t = 8 s) that Ctrl-C lands part way through it.
SLOW = FIRST.replace("n: [11]", "n: [61]").replace("[1.0, 1.3]", "[1.0, 1.2, 1.3]").replace(
    "{dt: 0.01, t_end: 0.5, times: [0.5]}", "{dt: 0.001, t_end: 8.0, times: [8.0]}")


@pytest.mark.slow
def test_a_study_interrupted_by_ctrl_c_resumes_without_recomputing_its_finished_files(tmp_path):
    (tmp_path / "slow.yaml").write_text(SLOW)
    cases = tmp_path / "results" / "first" / "cases"
    one_batch = ("--config", "batch_seconds=1000")
    stopped_snakemake(tmp_path, ["-j1", "--configfile", "slow.yaml", *one_batch],
                      lambda: cases.is_dir() and any(cases.glob("*.nc")), signal.SIGINT, 300)  # Ctrl-C
    finished = _stamps(cases)
    assert 1 <= len(finished) < 6, finished.keys()
    snakemake(tmp_path, "-j1", "--configfile", "slow.yaml", *one_batch)
    resumed = _stamps(cases)
    assert len(resumed) == 6 and {name: resumed[name] for name in finished} == finished
    log = tmp_path / "results" / "logs" / "first" / "batches" / "batch_0.log"
    assert sorted(_ran(log)) == sorted(name.removesuffix(".nc") for name in resumed if name not in finished)
