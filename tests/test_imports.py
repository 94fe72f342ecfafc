"""The package's imports flow one way: no module imports another that imports it back, whether at
the top or inside a function, and every module imports on its own."""
import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "sphstudy"
MODULES = sorted(".".join(("sphstudy", *path.relative_to(PACKAGE).with_suffix("").parts)).removesuffix(".__init__")
                 for path in PACKAGE.rglob("*.py"))


def _source(module):
    parts = module.split(".")[1:]
    path = PACKAGE.joinpath(*parts)
    return path / "__init__.py" if path.is_dir() else path.with_suffix(".py")


def imported(module):
    """The package modules ``module`` imports anywhere in its source (top level or in a function)."""
    is_package = _source(module).name == "__init__.py"
    found = set()
    for node in ast.walk(ast.parse(_source(module).read_text())):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names if alias.name.startswith("sphstudy.")}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".")[: len(module.split(".")) - node.level + is_package]
                origin = ".".join(base + ([node.module] if node.module else []))
            else:
                origin = node.module or ""
            if not origin.startswith("sphstudy"):
                continue
            for alias in node.names:  # `from . import x` names a module where one exists
                candidate = f"{origin}.{alias.name}"
                found.add(candidate if candidate in MODULES else origin)
    return {name for name in found if name in MODULES and name != module}


def cycle():
    """One import cycle among the package's modules, as a list of names, or None."""
    graph = {module: imported(module) for module in MODULES}
    state, stack = {}, []

    def visit(module):
        state[module] = "open"
        stack.append(module)
        for other in sorted(graph[module]):
            if state.get(other) == "open":
                return stack[stack.index(other):] + [other]
            if other not in state and (found := visit(other)):
                return found
        state[module] = "done"
        stack.pop()
        return None

    return next((found for module in MODULES if module not in state and (found := visit(module))), None)


def test_no_module_imports_one_that_imports_it_back():
    assert cycle() is None


def test_the_cycle_finder_finds_a_hidden_function_level_cycle(monkeypatch):
    """Control: a function-level import back into case (the kind that used to dodge a circle)."""
    real = imported
    back = {"sphstudy.common.parameters": {"sphstudy.cases.case"}}
    monkeypatch.setitem(globals(), "imported", lambda module: real(module) | back.get(module, set()))
    assert cycle() is not None and "sphstudy.cases.case" in cycle()


@pytest.mark.parametrize("module", MODULES)
def test_every_module_imports_on_its_own(module):
    assert subprocess.run([sys.executable, "-c", f"import {module}"], capture_output=True).returncode == 0
