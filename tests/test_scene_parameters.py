"""Scenes declare their own parameters (``Scene.parameters``), from which ``Case`` takes its fields,
and their own defaults, which a case's name does not depend on (``Case.named_default``)."""
import dataclasses
import os
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

from sphstudy import Case, CaseError
from sphstudy.cases.case import PARAMETERS
from sphstudy.cases.names import case_from_name, cli_args
from sphstudy.common.parameters import Number, declare
from sphstudy.scenes import SCENE_PARAMETERS, SCENES, SceneEntryPointError, declarations, entry_point_scene
from sphstudy.scenes.plate import Plate
from sphstudy.study.configs import load_study

ROOT = Path(__file__).resolve().parents[1]
COUETTE = load_study(ROOT / "params" / "couette.yaml").cases


def test_each_scene_parameter_sits_right_after_the_common_one_it_follows():
    fields = [f.name for f in dataclasses.fields(Case)]
    common = [name for name in fields if name not in SCENE_PARAMETERS]
    for name, declared in SCENE_PARAMETERS.items():
        before = fields[:fields.index(name)]
        last_common = [n for n in before if n in common][-1]
        assert last_common == (declared.follows or common[-1]), name


def test_sphstudy_run_of_the_couette_scene_alone_is_the_couette_studys_reference_case():
    """Refused before (alpha 1 to t_end 8: the spot reached the plates); now the study's case at
    n = 81, alpha = 1e-3, Brookshaw, under the very name the study gives it."""
    reference = next(case for case in COUETTE if case.n == 81 and case.alpha == 1e-3 and case.gamma == 1.0
                     and case.method == "sph" and case.laplacian == "brookshaw")
    case = Case(scene="couette")
    assert case == reference and case.name() == reference.name()
    assert cli_args(case) == ["--scene", "couette"]


@pytest.mark.parametrize("advection", ["muscl", "weno5", "comoving"])
def test_the_grid_on_the_couette_scene_takes_the_defaults_its_scheme_needs(advection):
    case = Case(scene="couette", method="fd", advection=advection)
    assert (case.ghost, case.integrator) == (False, "ssp_rk3")
    assert case == next(c for c in COUETTE if c.method == "fd" and c.n == 81 and c.alpha == 1e-3
                        and c.gamma == 1.0 and c.advection == advection)


@pytest.mark.parametrize("given", [{"ghost": True}, {"integrator": "rk4", "advection": "weno5"}])
def test_a_value_given_that_the_grid_cannot_use_is_still_refused(given):
    with pytest.raises(CaseError):
        Case(scene="couette", method="fd", **given)


def test_every_couette_study_name_reads_back_as_its_case():
    """A name lists what differs from the declared defaults, so reading one must restore those
    (alpha 1, t_end 8, ...), not the scene's (alpha 1e-3, t_end 3)."""
    for case in COUETTE:
        assert case_from_name(case.name()) == case
    loose = Case(scene="couette", alpha=0.1, t_end=1.0, times=(1.0,), dt=0.01, integrator="rk4")
    assert case_from_name(loose.name()) == loose


def test_a_scene_default_changes_no_name(monkeypatch):
    """Moving a scene's defaults leaves the names of cases given in full as they were."""
    case = next(iter(COUETTE))
    given = case.parameters()
    monkeypatch.setattr(type(SCENES["couette"]), "defaults", lambda self, c: {"n": 41, "t_end": 2.0})
    assert Case(**given).name() == case.name()


def test_shared_parameters_are_one_declaration_and_a_second_one_is_refused():
    assert SCENES["cellular"].parameters["sigma0"] is SCENES["couette"].parameters["sigma0"]
    other = SimpleNamespace(name="hot", parameters={"Tb": declare(20.0, "degree_Celsius", "wall", Number(-1e3))})
    with pytest.raises(ValueError, match="parameter 'Tb' is declared otherwise by the scene plate"):
        declarations([*SCENES.values(), other])


class _Point(SimpleNamespace):
    """An entry point whose ``load`` gives ``scene``."""

    def load(self):
        return self.scene


def _point(scene):
    return _Point(name=scene.name, value=f"own:{type(scene).__name__}", dist=None, scene=scene)


class _Warm(Plate):
    name = "warm"
    parameters = {**Plate.parameters, "q": declare(1.0, "W cm-2", "heat flux", Number(0.0))}


class _Hot(Plate):
    name = "hot"
    parameters = {**Plate.parameters, "Tb": declare(20.0, "degree_Celsius", "wall", Number(-1e3))}


def test_a_users_scene_may_declare_a_parameter_of_its_own_but_not_redeclare_one():
    """Refused before (its uses listed 'q', not a built-in scene's parameter)."""
    declared = declarations(list(SCENES.values()))
    assert entry_point_scene(_point(_Warm()), SCENES, declared).uses == ("L", "H", "Tb", "q")
    with pytest.raises(SceneEntryPointError) as raised:
        entry_point_scene(_point(_Hot()), SCENES, declared)
    assert "\n" not in str(raised.value) and "'Tb' is declared otherwise by the scene plate" in str(raised.value)


def _own_scene_process(tmp_path, module, code):
    """Run ``code`` in a process whose registry holds the scene of ``module`` (entry point own:Own)."""
    info = tmp_path / "own-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: own\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text("[sphstudy.scenes]\nown = own:Own\n")
    (tmp_path / "own.py").write_text(module)
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": f"{tmp_path}{os.pathsep}{ROOT / 'src'}"})


OWN = ("from sphstudy.common.parameters import Number, declare\nfrom sphstudy.scenes.plate import Plate\n"
       "class Own(Plate):\n    name = 'own'\n    parameters = {**Plate.parameters, {name!r}: "
       "declare(1.0, 'W cm-2', 'heat flux', Number(0.0))}\n")


def test_a_users_own_parameter_is_a_case_field_after_the_common_ones(tmp_path):
    result = _own_scene_process(tmp_path, OWN.replace("{name!r}", "'q'"),
                                "import dataclasses; from sphstudy import Case\n"
                                "print([f.name for f in dataclasses.fields(Case)][-1], Case(scene='own', q=2.0).name())\n"
                                "Case(scene='plate', q=2.0)")
    assert result.stdout.split() == ["q", "own_n41_h1.28_ghost1_q2"]
    assert result.stderr.strip().splitlines()[-1].startswith("sphstudy.common.parameters.CaseError: q = 2.0: only")


def test_a_users_parameter_named_like_a_common_one_stops_the_import_in_one_line(tmp_path):
    result = _own_scene_process(tmp_path, OWN.replace("{name!r}", "'alpha'"), "import sphstudy.cases.case")
    assert result.returncode != 0
    assert result.stderr.strip().splitlines()[-1] == (
        "TypeError: scene own (own.Own) declares the parameter 'alpha', which every scene has; give its "
        "own another name")


def test_the_declarations_make_the_parameters():
    assert {name: PARAMETERS[name].default for name in SCENE_PARAMETERS} == {
        name: declared.default for name, declared in SCENE_PARAMETERS.items()}
