"""Batches: case names read back, stable grouping, and a batch's files equal to lone runs'."""
import collections
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from hypothesis import given, settings
from hypothesis import strategies as st

from sphstudy import Case, CaseError, write_case
from sphstudy.running import batch
from sphstudy.cases import cost
from sphstudy.cases.names import case_from_name
from sphstudy.running.solver import solve

cases = st.sampled_from([{}, {"jitter": 0.1}, {"jitter": 0.1, "seed": 7}]).flatmap(lambda jittered: st.builds(
    Case,
    **{name: st.just(value) for name, value in jittered.items()},
    n=st.sampled_from([5, 11, 21, 41]),
    h_over_dx=st.sampled_from([0.8, 1.0, 1.28, 1.3333, 2.0]),
    ghost=st.booleans(),
    integrator=st.sampled_from(["euler", "leapfrog", "rk4", "crank_nicolson", "backward_euler"]),
    t_end=st.sampled_from([1.0, 2.0, 8.0]),
    Tb=st.sampled_from([0.0, -5.0, 12.5]),
    Ti=st.sampled_from([100.0, -3.5]),
    allow_unstable=st.booleans(),
))


@settings(max_examples=100, deadline=None)
@given(cases)
def test_a_case_is_read_back_from_its_name(case):
    assert case_from_name(case.name()) == case


@pytest.mark.parametrize("case", [
    Case(method="fd", ghost=False), Case(integrator="crank_nicolson", dt="accurate"),
    Case(dt="auto", dt_fraction=0.9), Case(t_end=2.0, times=(0.5, 1.0)), Case(L=5.0, H=2.5, n=21),
    Case(scene="convective_plate", hc=0.5, T_inf=20.0, k=2.0), Case(scene="disk", R=2.5, n=21, Tb=3.0),
    Case(scene="disk", method="fd", ghost=False),
])
def test_text_and_tuple_values_are_read_back(case):
    assert case_from_name(case.name()) == case


@pytest.mark.parametrize("stem, why", [
    ("plate", "not a case name"), ("plate_n41", "not a case name"), ("sphere_n41_fd", "not a case name"),
    ("plate_n41_sph", "not a case name"), ("plate_n41_h1.28_ghost1_foo3", "cannot read '_foo3'"),
    ("plate_n41_h1.28_ghost1_n5", "cannot read '_n5'"),
    ("plate_n41_h1.28_ghost1_dt0.0010", "not a canonical case name"),
    ("plate_n41_h1.280_ghost1", "not a canonical case name"),
])
def test_other_stems_are_refused(stem, why):
    with pytest.raises(CaseError, match=why):
        case_from_name(stem)


@given(st.integers(0, 2**64 - 1), st.integers(1, 200))
def test_jump_hash_moves_keys_only_into_the_new_bucket(key, buckets):
    before, after = batch.jump_hash(key, buckets), batch.jump_hash(key, buckets + 1)
    assert 0 <= before < buckets
    assert after in (before, buckets)


def test_jump_hash_spreads_keys_evenly():
    counts = collections.Counter(batch.jump_hash(batch._key(f"case{i}"), 10) for i in range(20000))
    assert sorted(counts) == list(range(10))
    assert max(counts.values()) < 1.1 * 2000 and min(counts.values()) > 0.9 * 2000


def _study(count, n=21):
    return [Case(n=n, h_over_dx=round(0.8 + 0.01 * k, 2), ghost=bool(k % 2)) for k in range(count)]


def _membership(plan):
    return {name: {case.name() for case in members} for name, members in plan.items()}


@pytest.mark.parametrize("count", [1, 10, 57, 200])
def test_adding_a_case_changes_only_the_batch_it_lands_in(count):
    old = _membership(batch.plan(_study(count), target_seconds=0.5))
    extra = Case(n=21, h_over_dx=3.5)
    new = _membership(batch.plan([*_study(count), extra], target_seconds=0.5))
    holder = next(name for name, members in new.items() if extra.name() in members)
    for name, members in new.items():
        if name == holder:
            continue
        if name in old:  # an existing batch keeps its cases, or loses some to a new batch
            assert members <= old[name]
        else:  # a batch added because the class grew: only cases that moved out of others
            assert all(any(case in old[k] for k in old) for case in members)
    everything = [case for members in new.values() for case in members]
    assert len(everything) == len(set(everything)) == count + 1


def test_batches_follow_the_estimated_work():
    cheap, costly = _study(100, n=21), _study(100, n=81)
    everything = [*cheap, *costly]
    total = sum(map(cost.estimated_seconds, everything))
    plan = batch.plan(everything, target_seconds=total / 8)
    assert len(plan) == 8  # ceil(work / target) batches
    work = [sum(map(cost.estimated_seconds, members)) for members in plan.values()]
    # Hashing spreads the costs: no batch is empty of work or carries twice the mean (with 200
    # cases whose costs differ 20-fold, 0.5 to 1.75 of the mean here).
    assert max(work) < 2.0 * total / 8 and min(work) > 0.4 * total / 8
    assert all({case.n for case in members} == {21, 81} for members in plan.values())
    # the model: a case at n = 161 costs tens of times one at n = 21 (measured: ~60)
    ratio = cost.estimated_seconds(Case(n=161)) / batch.estimated_seconds(Case(n=21))
    assert 25 < ratio < 80


def test_plan_refuses_a_target_that_is_not_positive():
    with pytest.raises(ValueError, match="target_seconds = 0"):
        batch.plan(_study(3), target_seconds=0)


TINY = dict(n=11, t_end=0.5, dt=0.01, times=(0.25,))


def test_a_batch_writes_what_lone_runs_give_and_goes_on_after_a_failure(tmp_path, monkeypatch):
    good = [Case(**TINY, h_over_dx=h) for h in (1.0, 1.5)]
    refused = Case(n=11, t_end=2.0, times=(1.0,), dt=1.0)  # above the Euler limit 0.57 s at n = 11
    broken = Case(**TINY, h_over_dx=2.0)  # made to fail with an unexpected error below
    paths = [tmp_path / f"{case.name()}.nc" for case in (*good, refused, broken)]
    def solve_or_fail(case):
        if case.name() == broken.name():
            raise MemoryError("pretend the machine ran out")
        return solve(case)

    monkeypatch.setattr("sphstudy.running.solver.solve", solve_or_fail)
    log = tmp_path / "batch.log"
    with open(log, "w") as out:
        failed = batch.run(paths, jobs=1, log=out)
    assert failed == 1
    warmed, *lines = log.read_text().splitlines()
    assert warmed.startswith("[warm, ") and "1 kind(s) of case" in warmed
    assert len(lines) == 4 and all(case.name() in line for case, line in zip((*good, refused, broken), lines))
    assert "FAILED: MemoryError" in lines[3] and not paths[3].exists()
    for case, path in zip(good, paths):
        alone = tmp_path / "alone.nc"
        write_case(solve(case), alone)
        with xr.open_dataset(path) as ds, xr.open_dataset(alone) as ref:
            assert ds.attrs["status"] == "completed"
            for name in ("T", "error", "centre_error"):
                np.testing.assert_array_equal(ds[name].values, ref[name].values)
    with xr.open_dataset(paths[2]) as ds:
        assert ds.attrs["status"] == "refused" and "T" not in ds


def test_a_bad_file_name_stops_the_batch_before_any_case_runs(tmp_path):
    good = tmp_path / f"{Case(**TINY).name()}.nc"
    with pytest.raises(CaseError, match="not a case name"):
        batch.run([good, tmp_path / "notes.nc"])
    assert not good.exists()


@pytest.mark.slow
def test_cases_in_worker_processes_give_the_same_files(tmp_path):
    cases_ = [Case(**TINY, h_over_dx=h) for h in (1.0, 1.28, 1.5)]
    serial = [tmp_path / "serial" / f"{case.name()}.nc" for case in cases_]
    parallel = [tmp_path / "parallel" / f"{case.name()}.nc" for case in cases_]
    assert batch.run(serial, jobs=1) == 0 and batch.run(parallel, jobs=2) == 0
    for one, other in zip(serial, parallel):
        with xr.open_dataset(one) as a, xr.open_dataset(other) as b:
            np.testing.assert_array_equal(a["T"].values, b["T"].values)


def test_not_in_study_names_the_command_that_makes_the_case():
    case = Case(n=21, h_over_dx=1.33)
    with pytest.raises(CaseError) as error:
        batch.not_in_study(case.name(), "study", "results/study/cases")
    message = str(error.value)
    assert "not a case of study 'study'" in message
    assert message.endswith(f"sphstudy run --n 21 --h-over-dx 1.33 -o results/study/cases/{case.name()}.nc")
    with pytest.raises(CaseError, match="not a case of study 'study', and 'notes' is not a case name"):
        batch.not_in_study("notes", "study", "results/study/cases")


def test_the_wildcard_pattern_excludes_exactly_the_study_cases():
    import re

    study = _study(5)
    pattern = re.compile(rf"results/cases/(?P<case>{batch.names_other_than(study)})\.nc$")
    assert all(pattern.match(f"results/cases/{case.name()}.nc") is None for case in study)
    other = Case(n=21, h_over_dx=3.0).name()
    assert pattern.match(f"results/cases/{other}.nc")["case"] == other
    assert pattern.match(f"results/cases/{study[0].name()}_seed1.nc") is not None



def test_an_interrupted_batch_says_which_files_it_wrote(tmp_path, monkeypatch, capsys):
    """Ctrl-C part way through a batch: the CLI's one line counts the files written and names
    those that were not, instead of "nothing written"."""
    from sphstudy.cli import main

    cases_ = [Case(**TINY, h_over_dx=h) for h in (1.0, 1.28, 1.5)]
    paths = [tmp_path / f"{case.name()}.nc" for case in cases_]
    real = batch._solve_and_write

    def interrupt_second(path, threads, allow_large):
        if Path(path).stem == cases_[1].name():
            raise KeyboardInterrupt
        return real(path, threads, allow_large)

    monkeypatch.setattr(batch, "_solve_and_write", interrupt_second)
    with pytest.raises(KeyboardInterrupt) as caught:
        batch.run(paths, jobs=1, log=open(tmp_path / "log", "w"))
    assert caught.value.outcome == (f"1 of 3 case files written; not written: "
                                    f"{cases_[1].name()}, {cases_[2].name()}")
    assert paths[0].exists() and not paths[1].exists() and not paths[2].exists()
    paths[0].unlink()
    assert main(["batch", *map(str, paths)]) == 130
    line = capsys.readouterr().err.strip()
    assert line == (f"sphstudy batch: interrupted; 1 of 3 case files written; not written: "
                    f"{cases_[1].name()}, {cases_[2].name()}"), line
    assert "nothing written" not in line


def test_warming_waits_for_another_process_warming(tmp_path):
    """Batches compile one at a time: warm() holds a lock in numba's cache folder, so a second
    batch on a cold cache waits for the first and then loads what it compiled."""
    import fcntl
    import os
    import subprocess
    import sys
    import time

    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    script = ("from sphstudy import Case; from sphstudy.running import batch; "
              "from sphstudy.common.jit_cache import cache_dir; "
              "print(cache_dir(), flush=True); input(); "
              "batch.warm([Case(n=11, t_end=0.5, dt=0.01, times=(0.25,))])")
    process = subprocess.Popen([sys.executable, "-c", script], env=env, text=True,
                               stdin=subprocess.PIPE, stdout=subprocess.PIPE)
    folder = Path(process.stdout.readline().strip())
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / "warm.lock", "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # another batch compiling
        process.stdin.write("\n")
        process.stdin.flush()
        time.sleep(2.0)
        assert process.poll() is None  # waiting
    out, _ = process.communicate(timeout=300)
    assert process.returncode == 0 and "1 kind(s) of case compiled or loaded" in out
    waited = float(out.split("waited ")[1].split(" s")[0])
    assert waited >= 1.5, out


def test_a_batch_refuses_a_case_too_large_for_its_machine_unless_told_to_allow_it(tmp_path):
    """allow_large is in no file name: without --allow-large a batch refuses (a failure record, no
    allocation) a case over the memory of the machine it runs on."""
    import xarray as xr

    path = tmp_path / f"{Case(n=20000, t_end=0.5).name()}.nc"
    assert batch.run([path], log=open(tmp_path / "log", "w")) == 0
    with xr.open_dataset(path) as refused:
        assert refused.attrs["status"] == "refused" and "allow_large" in refused.attrs["reason"]


def _solved_names(monkeypatch):
    """The names of the cases solve() is called on from here on (warm-ups at smaller n included)."""
    import sphstudy.running.solver

    names, real = [], sphstudy.running.solver.solve
    monkeypatch.setattr(sphstudy.running.solver, "solve", lambda case: names.append(case.name()) or real(case))
    return names


def _stamp(path):
    return path.stat().st_mtime_ns, path.read_bytes()


def test_a_batch_keeps_its_finished_current_files_and_runs_only_the_others(tmp_path, monkeypatch):
    old = [Case(**TINY, h_over_dx=h) for h in (1.0, 1.5)]
    refused = Case(n=11, t_end=2.0, times=(1.0,), dt=1.0)  # above the Euler limit: a failure record
    new = Case(**TINY, h_over_dx=1.28)
    paths = {case.name(): tmp_path / f"{case.name()}.nc" for case in (*old, refused, new)}
    batch.run([paths[c.name()] for c in (*old, refused)], log=open(tmp_path / "first.log", "w"))
    before = {name: _stamp(path) for name, path in paths.items() if path.exists()}
    solved = _solved_names(monkeypatch)
    log = tmp_path / "again.log"
    with open(log, "w") as out:
        assert batch.run(list(paths.values()), log=out) == 0
    assert new.name() in solved and not {c.name() for c in (*old, refused)} & set(solved)
    assert {name: _stamp(paths[name]) for name in before} == before
    kept = [line for line in log.read_text().splitlines() if line.startswith("[kept] ")]
    assert len(kept) == 3 and all(f"[kept] {c.name()}: " in text for c, text in zip((*old, refused), kept))
    with xr.open_dataset(paths[new.name()]) as ds:
        assert ds.attrs["status"] == "completed"


@pytest.mark.parametrize("change", ["edited", "other version", "other commit"])
def test_a_file_changed_or_of_other_code_is_not_finished(tmp_path, monkeypatch, change):
    import netCDF4

    case = Case(**TINY, h_over_dx=1.0)
    path = tmp_path / f"{case.name()}.nc"
    write_case(solve(case), path)
    assert batch.finished(path, case)
    if change == "edited":  # not resealed: its checksum no longer matches
        with netCDF4.Dataset(path, "a") as nc:
            nc.setncattr("build_seconds", 0.0)
    elif change == "other version":
        monkeypatch.setattr("sphstudy.common.provenance.VERSION", "0.0.0")
    else:
        monkeypatch.setattr("sphstudy.common.provenance.git_commit", lambda: "0" * 40)
    assert not batch.finished(path, case)


def test_a_file_of_another_case_or_refused_without_allow_large_is_not_finished(tmp_path):
    case = Case(**TINY, h_over_dx=1.0)
    path = tmp_path / f"{case.name()}.nc"
    write_case(solve(case.replace(h_over_dx=1.5)), path)  # sealed, but another case under this name
    assert not batch.finished(path, case)
    large = Case(n=20000, t_end=0.5)
    path = tmp_path / f"{large.name()}.nc"
    batch.run([path], log=open(tmp_path / "log", "w"))  # refused: over this machine's memory
    assert batch.finished(path, large) and not batch.finished(path, large.replace(allow_large=True))
