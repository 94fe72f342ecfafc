"""The package's folders are its layers: a module imports from its own folder and the folders below
it only (docs/layout.md lists them bottom first, each with its modules), and no folder imports the
package's root (the Python API and the command)."""
import re
from pathlib import Path

from test_imports import MODULES, imported

LAYOUT = Path(__file__).resolve().parents[1] / "docs" / "layout.md"
PACKAGE = Path(__file__).resolve().parents[1] / "src" / "sphstudy"


def layers():
    """The folders in docs/layout.md's folder table, bottom first."""
    return re.findall(r"^\| `(\w+)/` \| (?!`)", LAYOUT.read_text(), re.M)


def layer(module, order):
    """Height of ``module``'s folder; the root's modules stand above every folder."""
    parts = module.split(".")
    return order.index(parts[1]) if len(parts) > 1 and parts[1] in order else len(order)


def upward(graph, order):
    """(importer, imported) pairs that import from a higher folder."""
    return sorted((module, other) for module, others in graph.items() for other in others
                  if layer(other, order) > layer(module, order))


def test_layout_lists_every_folder_and_module():
    order = layers()
    folders = sorted(path.name for path in PACKAGE.iterdir() if (path / "__init__.py").exists())
    assert sorted(order) == folders and len(order) == len(set(order))
    text = LAYOUT.read_text()
    named = [path.relative_to(PACKAGE) for path in PACKAGE.rglob("*.py")
             if path.name != "__init__.py" and "__pycache__" not in path.parts]
    assert [str(path) for path in named if f"`{path.name}`" not in text] == []


def test_no_module_imports_from_a_higher_folder():
    order = layers()
    assert upward({module: imported(module) for module in MODULES}, order) == []


def test_an_upward_import_is_caught():
    """Control: the scenes reading the case (a higher folder) is found."""
    order = layers()
    graph = {module: imported(module) for module in MODULES}
    graph["sphstudy.scenes.base"] = graph["sphstudy.scenes.base"] | {"sphstudy.cases.case"}
    graph["sphstudy.sph.kernels"] = {"sphstudy.cli"}
    assert upward(graph, order) == [("sphstudy.scenes.base", "sphstudy.cases.case"),
                                    ("sphstudy.sph.kernels", "sphstudy.cli")]
