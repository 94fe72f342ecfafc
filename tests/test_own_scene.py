"""A user's own scene, found through the entry point group sphstudy.scenes (docs/own_scene.md): the
example package examples/own_scene installed as pip installs it (offline, into a folder on
PYTHONPATH, not into the shared venv), run by ``sphstudy run`` and by a tiny snakemake study and
compared with the five-point grid's own decaying mode; and the one-line error of each wrong
entry point, naming it and its distribution."""
import os
import shutil
import subprocess
import sys
from importlib.metadata import distributions
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from sphstudy import load_table
from sphstudy.scenes import ENTRY_POINT_GROUP, SCENES, SceneEntryPointError, with_entry_points

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "own_scene"
# The example's one-mode plate at its defaults (L = H = 10 cm, alpha = 1 cm2 s-1, Ti = 100, Tb = 0),
# solved by the grid with RK4 (whose time error, ~1e-13 here, is far below the space error).
GRID = {"method": "fd", "integrator": "rk4", "dt": 0.01, "t_end": 1.0}


def grid_mode_error(n, t=1.0, L=10.0, alpha=1.0):
    """The five-point grid's centre error (percent of Ti) on the one-mode plate: the mode
    sin(pi x / L) sin(pi y / L) is an eigenvector of the grid's Laplacian with the rate
    2 (4 alpha / dx^2) sin^2(pi dx / 2 L), where the exact rate is 2 alpha pi^2 / L^2, so the centre
    error is 100 (exp(-exact rate t) - exp(-grid rate t))."""
    dx = L / (n - 1)
    exact = 2.0 * alpha * np.pi**2 / L**2
    grid = 2.0 * 4.0 * alpha / dx**2 * np.sin(np.pi * dx / (2.0 * L)) ** 2
    return 100.0 * (np.exp(-exact * t) - np.exp(-grid * t))


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """The environment of a process that sees the example scene: the example built and installed
    by pip from a copy of its folder (pyproject.toml and module) into a folder on PYTHONPATH."""
    folder = tmp_path_factory.mktemp("own_scene")
    shutil.copytree(EXAMPLE, folder / "source")
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-index",
                    "--no-build-isolation", "--target", str(folder / "site"), str(folder / "source")],
                   check=True, capture_output=True)
    return {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(folder / "site"), str(ROOT / "src"), *filter(None, [os.environ.get("PYTHONPATH")])])}


def sphstudy(env, *args, cwd=None):
    """``python -m sphstudy *args`` in environment ``env``, which must succeed; the finished process."""
    result = subprocess.run([sys.executable, "-m", "sphstudy", *args], env=env, cwd=cwd,
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    return result


def options(changes):
    """The ``sphstudy run`` options setting the parameters ``changes``."""
    return [item for name, value in changes.items() for item in (f"--{name.replace('_', '-')}", str(value))]


@pytest.mark.slow
def test_sphstudy_run_solves_the_installed_scene_and_the_grid_converges_to_its_mode(installed, tmp_path):
    """``sphstudy run --scene sine_plate`` (unknown to the old registry) runs the user's scene; the
    grid's centre error is the grid's own decaying mode less the exact one, and falls four times
    per halving of dx (second order) towards the exact single mode."""
    errors = []
    for n in (11, 21, 41):
        out = tmp_path / f"n{n}.nc"
        sphstudy(installed, "run", "--scene", "sine_plate", "--n", str(n), *options(GRID), "-q",
                 "-o", str(out))
        with xr.open_dataset(out) as ds:
            assert ds.attrs["scene"] == "sine_plate" and ds.attrs["status"] == "completed"
            centre = float(ds.centre_error[-1])
            # The mode's largest value is at the centre, and so is its error.
            assert float(ds.max_abs_error[-1]) == pytest.approx(abs(centre), rel=1e-9)
        assert centre == pytest.approx(grid_mode_error(n), rel=1e-6)
        errors.append(centre)
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((3.9 < ratios) & (ratios < 4.1)) and abs(errors[-1]) < 0.01


@pytest.mark.slow
def test_sph_on_the_installed_scene_starts_from_its_mode_and_stays_near_it(installed, tmp_path):
    """The docs' first command: SPH at the paper's optimum, measured against the scene's exact mode,
    starts from the scene's own initial field (from the plate's uniform Ti the error at t = 1 s would
    be the difference of the two solutions, tens of percent at the centre) and stays within a tenth
    of a percent of the mode."""
    out = tmp_path / "sph.nc"
    sphstudy(installed, "run", "--scene", "sine_plate", "--n", "21", "--t-end", "1", "-q", "-o", str(out))
    with xr.open_dataset(out) as ds:
        x, y = ds.x.values, ds.y.values
        mode = 100.0 * np.outer(np.sin(np.pi * y / 10.0), np.sin(np.pi * x / 10.0))
        np.testing.assert_allclose(ds.T_exact[-1].values, mode * np.exp(-2 * np.pi**2 / 100.0), atol=1e-12)
        assert float(ds.max_abs_error[-1]) < 0.1


@pytest.mark.slow
def test_a_snakemake_study_of_the_installed_scene_tabulates_its_cases(installed, tmp_path):
    """The Snakefile plans a config of the user's scene and its jobs run it: the table holds every
    case, each with the grid's own error on the exact mode."""
    (tmp_path / "own.yaml").write_text(
        "name: own\ngrid:\n  n: [11, 21, 41]\nfixed:\n  scene: sine_plate\n"
        + "".join(f"  {name}: {value}\n" for name, value in GRID.items()) + "figures: []\n")
    result = subprocess.run([sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"), "-j1",
                             "--configfile", "own.yaml"], cwd=tmp_path, env=installed,
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    table = load_table(tmp_path / "results" / "own")
    assert list(table.n.values) == [11, 21, 41] and table.attrs["scene"] == "sine_plate"
    assert list(table.status.values) == ["completed"] * 3
    assert all(str(name).startswith("sine_plate_n") for name in table.case.values)
    np.testing.assert_allclose(table.centre_error.values[:, -1], [grid_mode_error(n) for n in (11, 21, 41)],
                               rtol=1e-6)


# Wrong entry points, each in a distribution of its own: (entry point, module text, words of its error).
WRONG = {
    "fails_to_import": ("broken = own_broken:Broken", "import no_such_module_here\n",
                        "cannot be imported: ModuleNotFoundError: No module named 'no_such_module_here'"),
    "clashes_with_a_built_in": ("plate = own_clash:Clash",
                                "from sphstudy.scenes.plate import Plate\n"
                                "class Clash(Plate):\n    name = 'plate'\n",
                                "the name 'plate' is taken by the scene sphstudy.scenes.plate.Plate"),
    "not_a_scene": ("notone = own_notone:notone", "def notone():\n    pass\n",
                    "not a sphstudy.scenes.base.Scene"),
    "clashing_parameter": ("hot = own_hot:Hot",
                           "from sphstudy.scenes.plate import Plate\n"
                           "class Hot(Plate):\n    name = 'hot'\n    uses = ('L', 'H', 'Tb', 'alpha')\n",
                           "its uses lists 'alpha', not a scene parameter"),
    "another_name": ("warm = own_warm:Warm",
                     "from sphstudy.scenes.plate import Plate\nclass Warm(Plate):\n    name = 'tepid'\n",
                     "the scene's name is 'tepid'; the entry point's name must be the scene's name"),
}


def distribution(folder, project, point, module):
    """A folder on which importlib.metadata finds distribution ``project`` 1.0 (the METADATA and
    entry_points.txt pip writes into its dist-info) declaring ``point``, and its module."""
    info = folder / f"{project}-1.0.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {project}\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text(f"[{ENTRY_POINT_GROUP}]\n{point}\n")
    (folder / f"{point.split('= ')[1].split(':')[0]}.py").write_text(module)
    return folder


@pytest.mark.parametrize("wrong", WRONG)
def test_a_wrong_entry_point_is_one_line_naming_it_and_its_distribution(wrong, tmp_path, monkeypatch):
    point, module, words = WRONG[wrong]
    folder = distribution(tmp_path, f"own-{wrong}", point, module)
    monkeypatch.syspath_prepend(str(folder))
    points = [p for dist in distributions(path=[str(folder)]) for p in dist.entry_points
              if p.group == ENTRY_POINT_GROUP]
    with pytest.raises(SceneEntryPointError) as raised:
        with_entry_points(SCENES, points)
    message = str(raised.value)
    assert "\n" not in message
    assert message.startswith(f"scene entry point '{point}' (group sphstudy.scenes) of own-{wrong} 1.0: ")
    assert words in message


def test_a_right_entry_point_joins_the_registry_after_the_built_in_scenes(tmp_path, monkeypatch):
    """The example's own entry point (as its pyproject.toml declares it) gives its scene, last."""
    point = next(line for line in (EXAMPLE / "pyproject.toml").read_text().splitlines()
                 if line.startswith("sine_plate ="))
    folder = distribution(tmp_path, "sphstudy-sine-plate", point.replace('"', ""),
                          (EXAMPLE / "sine_plate.py").read_text())
    monkeypatch.syspath_prepend(str(folder))
    monkeypatch.delitem(sys.modules, "sine_plate", raising=False)
    points = [p for dist in distributions(path=[str(folder)]) for p in dist.entry_points]
    scenes = with_entry_points(SCENES, points)
    assert list(scenes) == [*SCENES, "sine_plate"] and type(scenes["sine_plate"]).__name__ == "SinePlate"


def test_a_process_with_a_broken_scene_installed_stops_with_its_line(tmp_path):
    """Building the registry in a process (as ``sphstudy run`` and the Snakefile do) applies the
    checks to the entry points installed on its path."""
    point, module, words = WRONG["not_a_scene"]
    folder = distribution(tmp_path, "own-not-a-scene", point, module)
    result = subprocess.run([sys.executable, "-c", "import sphstudy.scenes"], capture_output=True, text=True,
                            env={**os.environ, "PYTHONPATH": f"{folder}{os.pathsep}{ROOT / 'src'}"})
    assert result.returncode != 0
    assert result.stderr.strip().splitlines()[-1].startswith(
        f"sphstudy.common.parameters.SceneEntryPointError: scene entry point '{point}' (group sphstudy.scenes) "
        "of own-not-a-scene 1.0: ")


@pytest.mark.parametrize("how", ["python -m sphstudy", "the installed sphstudy"])
def test_the_command_with_a_broken_scene_installed_says_it_in_one_line(tmp_path, how):
    """``python -m sphstudy`` and the installed command (``__main__.main``) stop with the broken
    scene's line and status 2 (bad input), not a traceback."""
    point, module, words = WRONG["not_a_scene"]
    folder = distribution(tmp_path, "own-not-a-scene", point, module)
    start = ([sys.executable, "-m", "sphstudy"] if how == "python -m sphstudy"
             else [str(Path(sys.executable).with_name("sphstudy"))])
    result = subprocess.run([*start, "run", "--n", "11", "-q", "-o", str(tmp_path / "out.nc")],
                            capture_output=True, text=True,
                            env={**os.environ, "PYTHONPATH": f"{folder}{os.pathsep}{ROOT / 'src'}"})
    assert result.returncode == 2
    assert result.stderr.startswith(f"sphstudy: scene entry point '{point}' (group sphstudy.scenes) "
                                    "of own-not-a-scene 1.0: ")
    assert result.stderr.count("\n") == 1 and words in result.stderr
    assert not (tmp_path / "out.nc").exists()
