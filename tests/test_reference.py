"""A pinned reference (as pyro2 keeps one): the default study's centre errors at n = 21.

tests/reference/plate_n21.csv holds the signed centre error (percent of Ti) of every (h/dx, ghost)
of params/study.yaml's grid at n = 21 and each output time (1, 4, 8 s), written by
tests/reference/make_plate_n21.py. A fresh run must agree within TOLERANCE.

Why 1e-9 percent points, absolute: the run is deterministic, so on one machine it agrees to the
last bit; another CPU, numba/LLVM or numpy may reorder the sums of the 8000 steps and move the
last digits, about 1e-13 relative of errors of at most 9 %, i.e. ~1e-12 percent points. A change of
the method is far larger: near the crossing at 1.25 the centre error at t = 8 s changes by about
10 percent points per unit h/dx, so moving the crossing (1.2485 at n = 41) by 1e-4 in h/dx moves these
numbers by about 1e-3 percent points, six orders above the tolerance.

If a change is meant to move the numbers, rerun the script and say why in the commit.
"""
import importlib.util
import math
from pathlib import Path

import pytest

REFERENCE = Path(__file__).resolve().parent / "reference"
TOLERANCE = 1e-9  # percent points of Ti, absolute (see the module doc)


def _maker():
    """tests/reference/make_plate_n21.py as a module: the cases and the runs come from there, so a
    rename in the package's public API (Case, run_case) is one change in that script."""
    spec = importlib.util.spec_from_file_location("make_plate_n21", REFERENCE / "make_plate_n21.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_reference_covers_the_default_grid():
    maker = _maker()
    stored = maker.read()
    cases = maker.study_cases()
    assert len(cases) == 26  # 13 h/dx x ghosts
    expected = {(c.h_over_dx, c.ghost, float(t)) for c in cases for t in c.times}
    assert set(stored) == expected
    assert all(math.isfinite(v) for v in stored.values())


def test_fresh_run_matches_the_reference():
    maker = _maker()
    stored = maker.read()
    fresh = {(h, ghost, t): error for h, ghost, t, error in maker.rows(maker.study_cases())}
    assert set(fresh) == set(stored)
    worst = max(fresh, key=lambda key: abs(fresh[key] - stored[key]))
    assert fresh[worst] == pytest.approx(stored[worst], abs=TOLERANCE, rel=0), (
        f"centre error at h/dx = {worst[0]}, ghost = {worst[1]}, t = {worst[2]} s moved from "
        f"{stored[worst]!r} to {fresh[worst]!r} percent of Ti (tolerance {TOLERANCE:g}); if meant, "
        "rerun tests/reference/make_plate_n21.py")


def test_reference_keeps_the_sign_change_near_1_25():
    """The stored values themselves: with ghosts the centre error at t = 8 s changes sign between
    h/dx = 1.25 and 1.28 at n = 21 (refined: 1.2610, docs/measured/optimum.md)."""
    stored = _maker().read()
    assert stored[(1.25, True, 8.0)] < 0 < stored[(1.28, True, 8.0)]
