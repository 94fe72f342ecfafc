"""Provenance: the commit an installed copy (not a checkout) records."""
import subprocess
import sys
from pathlib import Path


from sphstudy.common import provenance

ROOT = Path(__file__).resolve().parents[1]


def _head():
    return subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                          check=True).stdout.strip()


def test_a_build_from_a_checkout_records_its_commit(tmp_path):
    """setup.py's build_py (what a wheel or ``pip install .`` runs) writes the commit into the built
    package, and the built copy, imported away from any checkout, reports it."""
    subprocess.run([sys.executable, "setup.py", "-q", "build_py", "--build-lib", str(tmp_path / "site")],
                   cwd=ROOT, check=True, capture_output=True)
    result = subprocess.run([sys.executable, "-c", "import sphstudy, sphstudy.common.provenance as p; "
                             "print(sphstudy.__file__); print(p.git_commit())"],
                            cwd=tmp_path, env={"PATH": "/usr/bin:/bin", "PYTHONPATH": str(tmp_path / "site")},
                            capture_output=True, text=True, check=True)
    where, commit = result.stdout.split()
    assert where.startswith(str(tmp_path / "site"))
    assert commit.removesuffix("+dirty") == _head()


def test_an_installed_copy_without_a_record_says_unknown(tmp_path, monkeypatch):
    package = tmp_path / "sphstudy"
    package.mkdir()
    monkeypatch.setattr(provenance, "distribution", lambda name: (_ for _ in ()).throw(
        provenance.PackageNotFoundError(name)))
    assert provenance.build_commit(package) == "unknown"
    (package / "BUILD_COMMIT").write_text("abc123\n")
    assert provenance.build_commit(package) == "abc123"
