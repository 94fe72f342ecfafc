"""The table of Case parameters in docs/parameters.md, generated from their declarations:
``python -m sphstudy.cases.parameter_table`` prints it (a test checks the file holds it)."""
from .case import PARAMETERS, condition
from ..common.parameters import CaseError


def markdown():
    """The parameters as a Markdown table, one row each."""
    rows = ["| parameter | default | unit | allowed | what |", "|---|---|---|---|---|"]
    for name, declared in PARAMETERS.items():
        allowed = declared.check.allowed()
        if condition(name):
            allowed += f"; only with {str(CaseError(condition(name)))}"
        rows.append(f"| `{name}` | {declared.shown_default} | {declared.unit} | {allowed} | {declared.help} |")
    return "\n".join(rows) + "\n"


if __name__ == "__main__":
    print(markdown(), end="")
