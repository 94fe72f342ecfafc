"""The Snakefile: what it plans for each config, its hints and overrides, a tiny study end to end
(locally, resumed after a kill, and under a cluster executor)."""
import importlib.util
import os
import re
import signal
import site
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr
import yaml

from sphstudy import Case, load_table
from sphstudy.running import batch
from sphstudy.study import figures
from sphstudy.study.configs import load_study
from sphstudy.running.solver import solve
from snakemake_runs import ENV, ROOT, SNAKEMAKE, snakemake, stopped_snakemake



def planned_jobs(result):
    """{rule: count} from the job stats of a dry run."""
    return {rule: int(count) for rule, count in re.findall(r"^(\w+)\s+(\d+)$", result.stdout, re.M)
            if rule != "total"}


def planned_outputs(result):
    """{rule: [output files]} of the jobs of a dry run (without the flags it shows, e.g. "(update)")."""
    return {rule: [re.sub(r" \(\w+\)$", "", file) for file in outputs.split(", ")] for rule, outputs
            in re.findall(r"^rule (\w+):\n\s+output: (.*)$", result.stdout, re.M)}


def expected_jobs(config_path, **settings):
    """The jobs the Snakefile should plan for a config: one per batch of ``batch.plan``, the
    config, the table and the figure jobs of ``figures.jobs`` (two unless the settings say)."""
    the_study = load_study(config_path)
    plan = batch.plan(the_study.cases, settings.get("batch_seconds", batch.TARGET_SECONDS))
    drawn = figures.jobs(figures.figure_files(the_study.figures, the_study.times),
                         settings.get("figure_jobs", 2))
    return {**dict.fromkeys(plan, 1), "study_config": 1, "table": 1, "all": 1,
            **dict.fromkeys(drawn, 1),
            **({"optimise": 1} if the_study.optimise else {})}, plan


def test_the_jobs_conda_environment_has_the_packages_run_time_dependencies():
    """envs/sphstudy.yaml (`snakemake --sdm conda`) lists pyproject.toml's dependencies with the
    same lower bounds, but Snakemake, which runs the jobs and is not imported by them, and adds
    Python itself."""
    tomllib = pytest.importorskip("tomllib")
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    wanted = {re.split("[<>=]", spec)[0].lower(): spec for spec in project["dependencies"]}
    environment = yaml.safe_load((ROOT / "envs" / "sphstudy.yaml").read_text())["dependencies"]
    listed = {re.split("[<>=]", spec)[0].lower(): spec for spec in environment}
    assert listed.pop("python") == f"python{project['requires-python']}"
    assert {name: spec.lower() for name, spec in listed.items()} == {
        name: spec.lower() for name, spec in wanted.items() if name != "snakemake"}


@pytest.mark.parametrize("config", ["study.yaml", "fine.yaml", "hard.yaml", "speed.yaml"])
@pytest.mark.slow
def test_dry_run_plans_each_batch_once_and_every_case_in_one(tmp_path, config):
    path = ROOT / "params" / config
    result = snakemake(tmp_path, "-n", "--configfile", str(path))
    jobs, plan = expected_jobs(path)
    the_study = load_study(path)
    assert planned_jobs(result) == jobs
    outputs = planned_outputs(result)
    for name, members in plan.items():
        assert outputs[name] == [f"results/{the_study.name}/cases/{case.name()}.nc" for case in members]
    assert not (tmp_path / "results").exists()


@pytest.mark.slow
def test_the_default_study_takes_overrides_of_single_keys(tmp_path):
    result = snakemake(tmp_path, "-n", "--config", "name=renamed")
    jobs, _ = expected_jobs(ROOT / "params" / "study.yaml")
    assert planned_jobs(result) == jobs
    assert "results/renamed/errors.nc" in result.stdout and "results/study/" not in result.stdout


@pytest.mark.slow
@pytest.mark.slow
def test_the_workflow_is_lint_clean(tmp_path):
    result = snakemake(tmp_path, "--lint", check=False)
    assert result.returncode == 0 and "Lints for" not in result.stdout + result.stderr, result.stdout


def test_typo_stops_before_any_job(tmp_path):
    config = yaml.safe_load((ROOT / "params" / "study.yaml").read_text())
    config["grid"]["h_over_dxx"] = config["grid"].pop("h_over_dx")
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump(config))
    result = snakemake(tmp_path, "-j1", "--configfile", "bad.yaml", check=False)
    assert result.returncode != 0
    assert result.stderr.strip().splitlines()[-1].startswith("invalid study config: grid: unknown "
                                                             "parameter 'h_over_dxx'")
    assert not (tmp_path / "results").exists()


@pytest.mark.slow
def test_a_case_outside_the_config_gets_a_hint_not_a_missing_rule(tmp_path):
    other = Case(n=41, h_over_dx=1.33).name()
    result = snakemake(tmp_path, "-n", f"results/study/cases/{other}.nc", check=False)
    assert result.returncode != 0
    text = result.stdout + result.stderr
    assert "MissingRuleException" not in text
    assert (f"results/study/cases/{other}.nc: not a case of study 'study'; add it to that config" in text
            and f"sphstudy run --h-over-dx 1.33 -o results/study/cases/{other}.nc" in text)


@pytest.mark.skipif(importlib.util.find_spec("snakemake_executor_plugin_slurm") is None,
                    reason="snakemake-executor-plugin-slurm is not installed")
@pytest.mark.slow
def test_the_slurm_profile_plans_the_study_in_larger_batches(tmp_path):
    result = snakemake(tmp_path, "-n", "--profile", str(ROOT / "profiles" / "slurm"))
    settings = yaml.safe_load((ROOT / "profiles" / "slurm" / "config.yaml").read_text())["config"]
    jobs, _ = expected_jobs(ROOT / "params" / "study.yaml", **settings)
    assert planned_jobs(result) == jobs
    assert "slurm_account=<account>" in result.stdout and "runtime=" in result.stdout


# dt = 0.1 s is above the Euler limit 2/|lambda|max = 0.092 s at n = 21, h/dx = 1: those two cases
# are refused and leave failure records; the other six run.
TINY = """
name: tiny
grid:
  n: [11, 21]
  h_over_dx: [1.0, 1.3]
  ghost: [false, true]
fixed:
  dt: 0.1
  t_end: 1.0
  times: [0.5]
"""
# Batches of about one case each, so that a tiny study still has several.
SMALL_BATCHES = ("--config", "batch_seconds=0.01")


def reference_errors(the_study):
    """{case name: centre error at each output time} solved directly, or None for a failed case."""
    errors = {}
    for case in the_study.cases:
        try:
            errors[case.name()] = solve(case).data_vars["centre_error"][1]
        except Exception:  # noqa: BLE001  (refused: no errors)
            errors[case.name()] = None
    return errors


def check_tiny_results(workdir):
    """The tiny study's files and table hold what solving each case directly gives."""
    the_study = load_study(workdir / "tiny.yaml")
    table = load_table(workdir / "results" / "tiny")
    assert dict(table.case.sizes) == {"n": 2, "h_over_dx": 2, "ghost": 2}
    for name, errors in reference_errors(the_study).items():
        with xr.open_dataset(workdir / "results" / "tiny" / "cases" / f"{name}.nc") as ds:
            a = ds.attrs
            point = table.sel(n=a["n"], h_over_dx=a["h_over_dx"], ghost=bool(a["ghost"]))
            assert str(point.case.values) == name and str(point.status.values) == a["status"]
            if errors is None:
                assert a["status"] == "refused" and point.centre_error.isnull().all()
            else:
                assert a["status"] == "completed"
                np.testing.assert_array_equal(ds.centre_error.values, errors)
                np.testing.assert_array_equal(point.centre_error.values, errors)
    return table


@pytest.mark.slow
def test_tiny_study_end_to_end(tmp_path):
    (tmp_path / "tiny.yaml").write_text(TINY)
    snakemake(tmp_path, "-j2", "--configfile", "tiny.yaml", *SMALL_BATCHES)
    out = tmp_path / "results" / "tiny"
    table = check_tiny_results(tmp_path)
    assert list(table.status.sel(n=21, h_over_dx=1.0).values) == ["refused", "refused"]

    # Each case's summary line is in its batch's log, under its name.
    logs = "".join(p.read_text() for p in (tmp_path / "results" / "logs" / "tiny" / "batches").glob("*.log"))
    for case in load_study(tmp_path / "tiny.yaml").cases:
        assert len(re.findall(rf"\] {re.escape(case.name())}: (completed|refused)", logs)) == 1

    # The optimum: the grid point of smallest |centre error| at t_end, per n and ghost setting.
    optimum = pd.read_csv(out / "optimum.csv")
    best = optimum[optimum.kind == "grid minimum"]
    assert len(best) == 4
    for row in best.itertuples():
        errors = {}
        for h in (1.0, 1.3):
            name = Case(n=row.n, h_over_dx=h, ghost=row.ghost, dt=0.1, t_end=1.0, times=(0.5,)).name()
            with xr.open_dataset(tmp_path / "results" / "tiny" / "cases" / f"{name}.nc") as ds:
                if "centre_error" in ds:
                    errors[h] = abs(float(ds.centre_error.sel(time=1.0)))
        assert row.h_over_dx == min(errors, key=errors.get)

    for name in ("fig3_error_vs_h", "contours_t0.5", "contours_t1", "timing", "speed_vs_error"):
        assert (out / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    timing = pd.read_csv(out / "timing.csv")
    measured = timing[timing.source == "measured here"].set_index(["n", "configuration"])
    assert len(measured) == 2 * 3
    conventional = measured.loc[(21, "conventional (h/dx = 1, no ghosts)")]
    assert conventional.status == "refused" and np.isnan(conventional.solve_seconds)
    completed = measured[measured.status == "completed"]
    assert len(completed) == 5
    assert (completed.case_seconds > completed.solve_seconds + completed.build_seconds).all()
    assert set(timing.case_seconds[timing.source != "measured here"]) == {31.82, 23.53, 87.0}
    assert len(pd.read_csv(out / "errors.csv")) == 8 * 2  # one row per case and output time

    # The report: one document with the workflow's description and every made figure's and table's
    # caption, rendered without reStructuredText errors.
    report = snakemake(tmp_path, "--configfile", "tiny.yaml", "--report", "results/report.html")
    assert "ERROR/" not in report.stdout + report.stderr
    html = (tmp_path / "results" / "report.html").read_text()
    study = load_study(tmp_path / "tiny.yaml")
    scenes = {case.scene for case in study.cases}
    for name in ("workflow", "errors", "optimum", *study.figures):  # each with its scene's caption
        opening = (ROOT / figures.caption(name, scenes, ROOT)).read_text().splitlines()[0][:40]
        assert opening in html, name

    # Regrouping the batches reruns nothing: membership is in no job's command, params or inputs.
    assert "Nothing to be done" in snakemake(tmp_path, "-n", "--configfile", "tiny.yaml").stdout

    # Forcing one case file reruns only the batch that holds it.
    target = Case(n=21, h_over_dx=1.3, dt=0.1, t_end=1.0, times=(0.5,)).name()
    forced = snakemake(tmp_path, "-n", "--configfile", "tiny.yaml", *SMALL_BATCHES, "-f",
                       f"results/tiny/cases/{target}.nc")
    (rule, outputs), = planned_outputs(forced).items()
    assert rule.startswith("batch_") and f"results/tiny/cases/{target}.nc" in outputs

    # Adding a value reruns only the batches holding new cases (4 new h/dx = 1.4 cases), then gathers.
    (tmp_path / "tiny.yaml").write_text(TINY.replace("1.3]", "1.3, 1.4]"))
    planned = snakemake(tmp_path, "-n", "--configfile", "tiny.yaml", *SMALL_BATCHES)
    batches = {rule: files for rule, files in planned_outputs(planned).items() if rule.startswith("batch_")}
    new = {f"results/tiny/cases/{Case(n=n, h_over_dx=1.4, ghost=g, dt=0.1, t_end=1.0, times=(0.5,)).name()}.nc"
           for n in (11, 21) for g in (False, True)}
    assert new <= {file for files in batches.values() for file in files}
    assert all(set(files) & new for files in batches.values())  # no batch without a new case


@pytest.mark.slow
def test_optimise_refines_the_crossing_a_grid_brackets(tmp_path):
    (tmp_path / "refine.yaml").write_text(
        "name: refine\ngrid:\n  h_over_dx: [1.2, 1.25, 1.3]\nfixed: {n: 21, ghost: true, dt: 0.01, "
        "t_end: 8.0, times: [8.0]}\nfigures: [fig3_error_vs_h]\noptimise: true\n")
    planned = snakemake(tmp_path, "-n", "-p", "--configfile", "refine.yaml").stdout
    assert "--refined results/refine/h_opt.csv" in planned  # Fig. 3 waits for and draws the refined optimum
    snakemake(tmp_path, "-j2", "--configfile", "refine.yaml")
    refined = pd.read_csv(tmp_path / "results" / "refine" / "h_opt.csv").set_index("kind")
    crossing = refined.loc["zero crossing"]
    assert 1.25 < crossing.h_over_dx < 1.3 and {*refined.index} == {"zero crossing", "max error minimum"}
    case = Case(n=21, h_over_dx=1.25, dt=0.01, t_end=8.0, times=(8.0,))
    below, above = (solve(case.replace(h_over_dx=crossing.h_over_dx + step)).data_vars["centre_error"][1][-1]
                    for step in (-2e-4, 2e-4))
    assert below * above < 0  # runs made here, not by the root finder, bracket it to 2e-4


@pytest.mark.slow
def test_a_killed_study_resumes_after_unlock(tmp_path):
    # Cases slow enough (n = 41 to t = 8 s, 8000 Euler steps) that the kill lands among the batches.
    (tmp_path / "tiny.yaml").write_text(TINY.replace("[11, 21]", "[11, 41]").replace(
        "dt: 0.1\n  t_end: 1.0\n  times: [0.5]", "dt: 0.001\n  t_end: 8.0\n  times: [0.5]"))
    cases = tmp_path / "results" / "tiny" / "cases"
    stopped_snakemake(tmp_path, ["-j2", "--configfile", "tiny.yaml", *SMALL_BATCHES],
                      lambda: cases.is_dir() and any(cases.glob("*.nc")), signal.SIGKILL, 120)  # a lost terminal
    assert len(list(cases.glob("*.nc"))) < 8
    locked = snakemake(tmp_path, "-j2", "--configfile", "tiny.yaml", check=False)
    assert locked.returncode != 0 and "LockException" in locked.stdout + locked.stderr
    snakemake(tmp_path, "--unlock", "--configfile", "tiny.yaml")  # the README's one command
    snakemake(tmp_path, "-j2", "--configfile", "tiny.yaml", *SMALL_BATCHES)
    the_study = load_study(tmp_path / "tiny.yaml")
    assert sorted(p.name for p in cases.iterdir()) == sorted(f"{c.name()}.nc" for c in the_study.cases)
    table = load_table(tmp_path / "results" / "tiny")
    for name, errors in reference_errors(the_study).items():
        with xr.open_dataset(cases / f"{name}.nc") as ds:
            np.testing.assert_array_equal(ds.centre_error.values, errors)
        assert name in table.case.values


@pytest.mark.slow
@pytest.mark.skipif(importlib.util.find_spec("snakemake_executor_plugin_cluster_generic") is None,
                    reason="snakemake-executor-plugin-cluster-generic is not installed")
def test_tiny_study_under_a_cluster_executor(tmp_path):
    # Each job script is started as its own process in the background, as a scheduler would on a
    # node, and reports through the files Snakemake's job script writes.
    (tmp_path / "tiny.yaml").write_text(TINY)
    submit = "sh -c 'sh \"$0\" > \"$0.out\" 2>&1 & echo $!'"
    result = snakemake(tmp_path, "--executor", "cluster-generic", "--cluster-generic-submit-cmd",
                       submit, "--jobs", "4", "--configfile", "tiny.yaml", *SMALL_BATCHES)
    assert "cluster-generic" in result.stdout + result.stderr
    check_tiny_results(tmp_path)


def _slurm_partition():
    """The default partition of a SLURM that answers here (.ci/slurm-node starts one), else None."""
    try:
        result = subprocess.run(["sinfo", "-h", "-o", "%P %T"], capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.TimeoutExpired):
        return None
    for line in result.stdout.splitlines():
        partition, state = line.split()
        if partition.endswith("*") and state == "idle":
            return partition.rstrip("*")
    return None


@pytest.mark.slow
@pytest.mark.skipif(importlib.util.find_spec("snakemake_executor_plugin_slurm") is None,
                    reason="snakemake-executor-plugin-slurm is not installed")
def test_tiny_study_through_the_slurm_profile_for_real(tmp_path):
    # Asked here, not at collection: sinfo waits 9 s for a controller that is not there, and every
    # collection of this file (each worker's, the quick tier's) would wait with it.
    partition = _slurm_partition()
    if partition is None:
        pytest.skip("no SLURM answers here (.ci/slurm-node starts a single-node one)")
    # The profile as a user fills it in: an account (not checked without accounting) and the partition.
    profile = tmp_path / "profile"
    profile.mkdir()
    text = (ROOT / "profiles" / "slurm" / "config.yaml").read_text()
    (profile / "config.yaml").write_text(
        text.replace("<account>", "sphstudy").replace("<partition>", partition))
    (tmp_path / "tiny.yaml").write_text(TINY)
    # squeue for job states: a single node has no accounting database for sacct.
    result = snakemake(tmp_path, "--profile", str(profile), "--configfile", "tiny.yaml", *SMALL_BATCHES,
                       "--slurm-status-command", "squeue", "--slurm-init-seconds-before-status-checks",
                       "2", timeout=600)
    check_tiny_results(tmp_path)
    # Every job ran through SLURM: its completed jobs carry this run's id as their name.
    run_id = re.search(r"SLURM run ID: (\S+)", result.stdout + result.stderr)[1]
    jobs = subprocess.run(["squeue", "-h", "-t", "all", "-n", run_id, "-o", "%k %T"],
                          capture_output=True, text=True).stdout.split("\n")
    rules = {line.split()[0] for line in jobs if line.endswith("COMPLETED")}
    the_study = load_study(tmp_path / "tiny.yaml")
    assert {f"rule_{name}" for name in batch.plan(the_study.cases, 0.01)} | {"rule_table"} <= rules


# Two configs with cases in common: "first" (the four cases below) and "second" (the same four and
# four more), tiny (n = 11, to t = 0.5 s).
FIRST = """
name: first
grid:
  n: [11]
  h_over_dx: [1.0, 1.3]
  ghost: [false, true]
fixed: {dt: 0.01, t_end: 0.5, times: [0.5]}
figures: []
"""
SECOND = FIRST.replace("name: first", "name: second").replace("[1.0, 1.3]", "[1.0, 1.3, 1.5, 1.8]")


def another_venv(folder):
    """The python of a new venv at ``folder`` that sees this interpreter's packages: made by
    ``python -m venv`` (from this one's base, whether or not this one is a venv), with a .pth file
    that adds this interpreter's site folders (and runs their .pth files, editable installs
    included). A link to a venv's python outside its folder would be the base interpreter, without
    the venv's packages."""
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(folder)], check=True)
    python = folder / "bin" / "python"
    purelib = subprocess.run([python, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
                             check=True, capture_output=True, text=True).stdout.strip()
    folders = [*site.getsitepackages(), *([site.getusersitepackages()] if site.ENABLE_USER_SITE else [])]
    Path(purelib, "parent_packages.pth").write_text(
        "".join(f"import site; site.addsitedir({f!r})\n" for f in folders if Path(f).is_dir()))
    return python


def test_another_venv_is_another_interpreter_with_these_packages(tmp_path):
    python = another_venv(tmp_path / "venv")
    seen = subprocess.run([python, "-c", "import sys, snakemake; print(sys.prefix); print(sys.executable)"],
                          check=True, capture_output=True, text=True).stdout.split()
    assert Path(seen[0]) == tmp_path / "venv" and seen[0] != sys.prefix and seen[1] != sys.executable


def _files_and_mtimes(folder):
    return {path: path.stat().st_mtime_ns for path in sorted(folder.rglob("*")) if path.is_file()}


@pytest.mark.slow
def test_forcing_and_interrupting_one_config_leaves_another_configs_files_alone(tmp_path):
    (tmp_path / "first.yaml").write_text(FIRST)
    (tmp_path / "second.yaml").write_text(SECOND)
    snakemake(tmp_path, "-j2", "--configfile", "first.yaml")
    first = {folder: _files_and_mtimes(tmp_path / "results" / folder)
             for folder in ("first", "logs/first", "benchmarks/first")}
    assert len(first["first"]) == 4 + 4 and first["logs/first"] and first["benchmarks/first"]
    # The second config, forced (-F: every job, as after a code change) and interrupted by Ctrl-C
    # (SIGINT to the terminal's process group) once its batch has started.
    log = tmp_path / "results" / "logs" / "second" / "batches"
    process = stopped_snakemake(tmp_path, ["-j2", "-F", "--configfile", "second.yaml"],
                                lambda: log.is_dir() and any(log.glob("*.log")), signal.SIGINT, 120)
    assert process.returncode != 0
    assert {folder: _files_and_mtimes(tmp_path / "results" / folder) for folder in first} == first
    # and finished, it too leaves them alone; its table is made from its own case files
    snakemake(tmp_path, "-j2", "--configfile", "second.yaml")
    assert {folder: _files_and_mtimes(tmp_path / "results" / folder) for folder in first} == first
    assert len(list((tmp_path / "results" / "second" / "cases").glob("*.nc"))) == 8
    # Another interpreter (a new venv) reruns nothing: its path is in no job's parameters or
    # recorded command.
    other = [str(another_venv(tmp_path / "venv")), *SNAKEMAKE[1:]]
    for config in ("first.yaml", "second.yaml"):
        result = subprocess.run([*other, "-n", "--configfile", config], cwd=tmp_path, env=ENV,
                                capture_output=True, text=True, check=True)
        assert "Nothing to be done" in result.stdout, result.stdout


SITECUSTOMIZE = '''
import os
if os.environ.get("SPHSTUDY_TEST_FAIL"):  # the case to fail, by name, with an unexpected error
    import pathlib
    from sphstudy.running import batch
    real = batch._solve_and_write
    def _fail(path, threads, allow_large):
        if pathlib.Path(path).stem == os.environ["SPHSTUDY_TEST_FAIL"]:
            raise RuntimeError("pretend a bug")
        return real(path, threads, allow_large)
    batch._solve_and_write = _fail
'''


@pytest.mark.slow
def test_a_failed_case_leaves_the_other_finished_cases_of_its_batch(tmp_path):
    (tmp_path / "first.yaml").write_text(FIRST)
    (tmp_path / "hook").mkdir()
    (tmp_path / "hook" / "sitecustomize.py").write_text(SITECUSTOMIZE)
    the_study = load_study(tmp_path / "first.yaml")
    assert len(batch.plan(the_study.cases)) == 1  # one batch holds the four cases
    broken = the_study.cases[1].name()
    env = {**os.environ, "SPHSTUDY_TEST_FAIL": broken,
           "PYTHONPATH": os.pathsep.join([str(tmp_path / "hook"), str(ROOT / "src"),
                                          ENV["PYTHONPATH"]])}
    failed = snakemake(tmp_path, "-j1", "--configfile", "first.yaml", check=False, env=env)
    assert failed.returncode != 0
    cases = tmp_path / "results" / "first" / "cases"
    assert sorted(p.stem for p in cases.glob("*.nc")) == sorted(
        c.name() for c in the_study.cases if c.name() != broken)
    for path in cases.glob("*.nc"):
        with xr.open_dataset(path) as ds:
            assert ds.attrs["status"] == "completed"
    log = (tmp_path / "results" / "logs" / "first" / "batches" / "batch_0.log").read_text()
    assert f"{broken}: FAILED: RuntimeError: pretend a bug" in log
    # Without the fault the next run completes the study.
    snakemake(tmp_path, "-j1", "--configfile", "first.yaml")
    assert len(list(cases.glob("*.nc"))) == 4


from test_bad_input import BOTH_WAYS  # noqa: E402  (the shared table of bad configs)


@pytest.mark.parametrize("text, words", BOTH_WAYS, ids=[t.replace("\n", " ")[:40] for t, _ in BOTH_WAYS])
def test_the_snakefile_gives_a_bad_config_the_verdict_load_study_gives(tmp_path, text, words):
    """One reading of a config: Snakemake parses --configfile its own way (YAML 1.1, duplicates
    kept), the Snakefile reads the file again strictly and stops with load_study's line."""
    (tmp_path / "bad.yaml").write_text(text)
    with pytest.raises(Exception) as caught:
        load_study(tmp_path / "bad.yaml", schema=ROOT / "params" / "schema.yaml")
    result = snakemake(tmp_path, "-n", "--configfile", "bad.yaml", check=False)
    assert result.returncode != 0
    last = result.stderr.strip().splitlines()[-1]
    assert last == f"invalid study config: {caught.value}", result.stderr[-2000:]
    assert "Traceback" not in result.stderr and all(word in last for word in words), last
    assert not (tmp_path / "results").exists()


@pytest.mark.parametrize("override, words", [
    ("t_end=10", ["'t_end' is a Case parameter", "fixed"]),
    ("fixd={n: 11}", ["'fixd'", "did you mean fixed"]),
    ("batch_seconds=fast", ["batch_seconds = 'fast'", "> 0"]),
    ("grid={n: [021]}", ["021", "17"]),
])
def test_a_bad_override_names_its_key(tmp_path, override, words):
    result = snakemake(tmp_path, "-n", "--config", override, check=False)
    last = result.stderr.strip().splitlines()[-1]
    assert result.returncode != 0 and last.startswith("invalid study config: ")
    assert "Traceback" not in result.stderr and all(word in last for word in words), last


def test_an_override_in_braces_is_read_as_yaml(tmp_path):
    """--config 'grid={...}': Snakemake passes every scalar in it as text; the Snakefile reads them
    as the same line in a file would, numbers as numbers (merged into the default grid)."""
    result = snakemake(tmp_path, "-n", "--config", "grid={n: [21], h_over_dx: [1.2, 1.25]}")
    the_study = load_study({**yaml.safe_load((ROOT / "params" / "study.yaml").read_text()),
                            "grid": {"n": [21], "h_over_dx": [1.2, 1.25], "ghost": [False, True]}})
    planned = {file for files in planned_outputs(result).values() for file in files}
    assert {f"results/study/cases/{case.name()}.nc" for case in the_study.cases} <= planned
    assert len(the_study.cases) == 4
