"""The moving scenes' stability limits are stored across processes (``jit_cache.stored``): a second
process reads the value the first computed, bit for bit equal to a fresh computation; another
argument or an edited source misses; a damaged or unwritable store is computed around, one line on
stderr. A computation is detected by counting calls of its Laplacian's weights (both limits call
``LAPLACIANS[laplacian]``; a stored value calls nothing)."""
import inspect
import json
import subprocess
import sys
from pathlib import Path

import numba
import pytest

from sphstudy.common import jit_cache
from sphstudy.running import carried_particles
from sphstudy.sph.laplacians import LAPLACIANS

# Cheap arguments: the unsheared frozen patch (one dense spectrum), a small lattice.
FROZEN = ("couette", "cubic_spline", "brookshaw", 1.0, False, "rk4", False)
LATTICE = ("rk4", "cubic_spline", "brookshaw", 1.3, 12)

# One process: both limits with the weights' calls counted, then their fresh (unstored) values.
# The store goes to the folder argv[1]: numba's loops keep the folder they were given at import.
COUNTED = f"""
import inspect, json, sys
import numba
from sphstudy.common import jit_cache
from sphstudy.running import carried_particles, moving_particles
from sphstudy.sph.laplacians import LAPLACIANS
numba.config.CACHE_DIR = sys.argv[1]
calls = []
weights = LAPLACIANS["brookshaw"]
LAPLACIANS["brookshaw"] = lambda *args: calls.append(1) or weights(*args)
out = {{}}
for name, limit, args in (("frozen_limit", moving_particles.frozen_limit, {FROZEN!r}),
                          ("lattice_limit", carried_particles.lattice_limit, {LATTICE!r})):
    before = len(calls)
    value = limit(*args)
    counted = len(calls) - before
    fresh = inspect.unwrap(limit)(*args)
    out[name] = [value.hex(), counted, fresh.hex()]
out["digest"] = jit_cache.package_digest()
print(json.dumps(out))
"""


def counted_run(folder):
    result = subprocess.run([sys.executable, "-c", COUNTED, str(folder)], capture_output=True, text=True,
                            check=True)
    return json.loads(result.stdout.splitlines()[-1])


@pytest.mark.slow
def test_a_second_process_reads_the_stored_limits_bit_for_bit(tmp_path):
    first, second = counted_run(tmp_path), counted_run(tmp_path)
    assert first.pop("digest") == second.pop("digest"), "the package's sources changed in between"
    for name in ("frozen_limit", "lattice_limit"):
        assert first[name][1] > 0, f"{name}: the first process computes"
        assert second[name][1] == 0, f"{name}: the second process reads the stored value"
        assert second[name][0] == first[name][0] == second[name][2], "stored equals fresh exactly"
    assert len(list((tmp_path / "stored").iterdir())) == 2


@pytest.fixture
def store(tmp_path, monkeypatch):
    """lattice_limit's stored layer (no in-process lru_cache) with a store in tmp_path, and the
    count of its computations."""
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))
    calls = []
    weights = LAPLACIANS["brookshaw"]
    monkeypatch.setitem(LAPLACIANS, "brookshaw", lambda *args: calls.append(1) or weights(*args))

    def computations(*args):
        before = len(calls)
        value = carried_particles.lattice_limit.__wrapped__(*args)
        return value, len(calls) > before

    return computations


def fresh(args):
    return inspect.unwrap(carried_particles.lattice_limit)(*args)


def test_the_same_arguments_hit_and_another_argument_misses(store):
    value, computed = store(*LATTICE)
    assert computed and value == fresh(LATTICE)
    assert store(*LATTICE) == (value, False)
    for changed in (LATTICE[:4] + (13,), LATTICE[:3] + (1.0, 12), ("euler",) + LATTICE[1:]):
        other, computed = store(*changed)
        assert computed and other == fresh(changed)
    assert store(*changed) == (other, False)


def test_an_edited_package_source_misses(store, monkeypatch):
    store(*LATTICE)
    monkeypatch.setattr(jit_cache, "package_digest", lambda: "an edited source")
    assert store(*LATTICE)[1]


def test_the_key_is_the_whole_packages_sources():
    """The stored limits' key covers every folder of the package (the limits' code is in running/,
    what it calls in sph/, scenes/, methods/), not only the folder of jit_cache.py."""
    import sphstudy

    assert jit_cache.package_digest() == jit_cache.package_digest.__wrapped__(Path(sphstudy.__file__).parent)


def test_the_key_follows_every_source_file(tmp_path):
    (tmp_path / "scenes").mkdir()
    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "scenes" / "b.py").write_text("y = 1\n")
    before = jit_cache.package_digest.__wrapped__(tmp_path)
    (tmp_path / "scenes" / "b.py").write_text("y = 2\n")
    assert jit_cache.package_digest.__wrapped__(tmp_path) != before


@pytest.mark.parametrize("damage", [lambda text: b"", lambda text: text[:-4].encode(),
                                    lambda text: b"\xff\xfe garbage\n", lambda text: b"\0" * len(text)],
                         ids=["empty", "cut short", "garbage", "zeros"])
def test_a_damaged_stored_value_is_computed_again_and_rewritten(store, tmp_path, capsys, damage):
    """A file cut short may still parse (a shorter mantissa): its missing newline gives it away."""
    value, _ = store(*LATTICE)
    (path,) = (tmp_path / "stored").iterdir()
    path.write_bytes(damage(path.read_text()))
    assert store(*LATTICE) == (value, True)
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(path) in err
    assert path.read_text() == value.hex() + "\n" and store(*LATTICE) == (value, False)


def test_an_unwritable_store_only_computes(store, tmp_path, capsys):
    (tmp_path / "stored").write_text("a file where the folder goes")
    value, computed = store(*LATTICE)
    assert computed and value == fresh(LATTICE)
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cannot store" in err
