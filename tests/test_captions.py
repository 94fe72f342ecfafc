"""Each study's report speaks of its own scene: the caption the workflow attaches to each of its
figures and tables (``figures.caption``, as the Snakefile calls it) exists and names no fact of
another scene; a table with nothing in it (the optimum of a study without an h/dx grid) is left
out of the report."""
import re
from pathlib import Path

import pytest

from sphstudy.study.configs import load_study
from sphstudy.study.figures import caption
from sphstudy.scenes import SCENES

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = sorted(path for path in (ROOT / "params").glob("*.yaml") if path.name != "schema.yaml")
# Words that only one scene's texts may use, and those of the scenes whose material moves.
FACTS = {"plate": [r"\bplate\b", r"\b0 °C", r"\b0 degC"], "convective_plate": [r"convective"],
         "disk": [r"\bdisk\b", r"circle"], "couette": [r"Couette", r"\bchannel\b", r"\bshear"],
         "cellular": [r"cellular", r"Taylor-Green", r"spectral"]}
MOVING = [r"\bPe\b", r"Peclet", r"\bflow\b"]


def forbidden(scene):
    """The facts of the other scenes (and of moving material, for a fixed scene)."""
    words = [w for other, facts in FACTS.items() if other != scene for w in facts]
    if scene == "convective_plate":  # a plate too
        words.remove(r"\bplate\b")
    return words + ([] if SCENES[scene].moving else MOVING)


def attached(study):
    """The captions a report of ``study`` holds, by what they caption (as the Snakefile attaches them)."""
    names = ["workflow", "errors", *study.figures]
    names += ["optimum"] if "h_over_dx" in study.grid_axes else []
    names += ["h_opt"] if study.optimise else []
    scenes = {case.scene for case in study.cases}
    return {name: caption(name, scenes, ROOT) for name in names}


@pytest.mark.parametrize("config", CONFIGS, ids=lambda path: path.stem)
def test_each_caption_speaks_of_the_studys_scene(config):
    study = load_study(config)
    (scene,) = {case.scene for case in study.cases}
    for name, path in attached(study).items():
        text = (ROOT / path).read_text()
        said = [word for word in forbidden(scene) if re.search(word, text)]
        assert not said, f"{config.name}: {path} (for {name}) speaks of {said}"


def test_a_scene_with_its_own_text_gets_it():
    assert caption("error_vs_time", {"couette"}, ROOT) == "report/couette/error_vs_time.rst"
    assert caption("error_vs_time", {"plate"}, ROOT) == "report/error_vs_time.rst"
    assert caption("workflow", {"plate", "disk"}, ROOT) == "report/workflow.rst"


def test_the_snakefile_attaches_the_scenes_captions_and_leaves_an_empty_optimum_out():
    snakefile = (ROOT / "Snakefile").read_text()
    reports = re.findall(r"report\((.*?)category", snakefile, re.S)
    assert reports and all("caption=caption(" in call for call in reports)
    assert re.search(r'report: caption\("workflow"\)', snakefile)
    optimum = re.search(r"optimum=report\(.*?\n(.*?)\n", snakefile, re.S)
    assert '"h_over_dx" in STUDY.grid_axes' in optimum.group(1)
