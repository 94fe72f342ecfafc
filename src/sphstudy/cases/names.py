"""A case as text and back: its file name read as a Case (``case_from_name``, the inverse of
``Case.name``), and the ``sphstudy run`` options that reproduce it (``cli_args``).

The file names say the cases (a batch's job needs nothing else), so reading a name must give back
exactly the case that wrote it: ``case_from_name(case.name()) == case`` for every case.
"""
import re

from .case import METHOD_PARAMETERS, NAME_HEAD, PARAMETERS, Case
from ..common.parameters import CaseError, canonical
from ..methods.spatial import METHODS
from ..scenes import SCENE_PARAMETERS, SCENES


def case_from_name(stem, allow_large=False):
    """The Case whose ``name()`` is ``stem`` (a case file's name without ``.nc``): the inverse of
    ``Case.name``, so a file name alone says which case to run; ``allow_large`` is not in a name
    (not ``in_name``), so it is given here. Raises CaseError if no case has that name."""
    scene = max((s for s in SCENES if stem.startswith(f"{s}_n")), key=len, default=None)
    start = re.fullmatch(r"n(\d+)((?:_.+)?)", stem[len(scene) + 1:] if scene else "")
    given, text = {}, ""
    if start is not None:
        given, text = {"scene": scene, "n": int(start[1])}, start[2]
        method = next((m for m in METHODS if m != PARAMETERS["method"].default
                       and re.match(rf"_{m}(_|$)", text)), PARAMETERS["method"].default)
        record = METHODS[method]
        text = text[len(method) + 1:] if method != PARAMETERS["method"].default else text
        given.update(method=method, **record.fixes)
        head = re.match("".join(rf"_{PARAMETERS[name].tag or name}([^_]+)" for name in record.head), text)
        values = [_read_value(item, PARAMETERS[name].default)
                  for name, item in zip(record.head, head.groups())] if head else [None]
    if start is None or head is None or None in values:
        raise CaseError(f"{stem!r} is not a case name (<scene>_n<n>_h<h/dx>_ghost<0|1>_..., or "
                        f"<scene>_n<n>_<method>_...)")
    given.update(zip(record.head, values))
    text = text[head.end():]
    rest = [name for name in PARAMETERS if name not in (*given, *NAME_HEAD) and PARAMETERS[name].in_name
            and (name not in METHOD_PARAMETERS or name in record.uses)
            and (name not in SCENE_PARAMETERS or name in SCENES[scene].uses)]
    changes = _parse_changes(text, rest)
    if changes is None:
        raise CaseError(f"{stem!r} is not a case name: cannot read {text!r} as parameters")
    # A parameter the name leaves out has its declared default (``Case.named_default``), where
    # the scene's own may differ: given, except one used only if another is set, which keeps the
    # scene's where the case does not use it (``_check_unused_parameters``).
    left_out = {name: PARAMETERS[name].default for name in rest
                if name not in changes and PARAMETERS[name].used_only_if is None}
    if "times" in left_out:
        left_out["times"] = SCENES[PARAMETERS["scene"].default].output_times(
            changes.get("t_end", PARAMETERS["t_end"].default))
    case = Case(**given, **changes, **left_out, allow_large=allow_large)
    if conditional := {name: case.named_default(name) for name in rest if name not in changes
                       and case.uses(name)[0] and getattr(case, name) != case.named_default(name)}:
        case = case.replace(**conditional)
    if case.name() != stem:
        raise CaseError(f"{stem!r} is not a canonical case name (that case is named {case.name()!r})")
    return case


def _parse_changes(text, names):
    """{name: value} from ``_<tag><value>`` items in field order (``names``), or None if ``text``
    cannot be read so. Text values (which may hold '_') are found by trying each later item boundary."""
    if not text:
        return {}
    for k, name in enumerate(names):
        tag = PARAMETERS[name].tag or name
        if not text.startswith(f"_{tag}"):
            continue
        body = text[len(tag) + 1:]
        later = names[k + 1:]
        ends = [m.start() for m in re.finditer("_", body)] + [len(body)]
        for end in ends:
            if end < len(body) and not any(body.startswith(f"_{PARAMETERS[n].tag or n}", end) for n in later):
                continue
            value = _read_value(body[:end], PARAMETERS[name].default)
            rest = None if value is None else _parse_changes(body[end:], later)
            if rest is not None:
                return {name: value, **rest}
    return None


def _read_value(text, default):
    """A value written by ``canonical`` for a parameter of ``default``'s type (text after '-')."""
    try:
        if isinstance(default, bool):
            return {"0": False, "1": True}[text]
        if isinstance(default, int):
            return int(text)
        if default is None:  # times: numbers joined by '-'
            return tuple(float(t) for t in text.split("-"))
        if text.startswith("-") and not _reads_as_number(text):
            return text[1:]  # text value (a dt rule, a kernel, ...)
        if isinstance(default, str):
            return None
        return float(text)
    except (KeyError, ValueError):
        return None


def _reads_as_number(text):
    try:
        float(text)
    except ValueError:
        return False
    return True



def cli_args(case):
    """The ``sphstudy run`` options that reproduce ``case``: those of the parameters that differ
    from the defaults ``sphstudy run`` takes (``Case.changes``: the scene's own among them; the
    scene is one), so a new parameter with a default leaves every existing command as it was."""
    args = []
    for name, value in case.changes().items():
        option = "--" + name.replace("_", "-")
        if isinstance(value, bool):
            args.append(option if value else "--no-" + name.replace("_", "-"))
        elif isinstance(value, tuple):
            args += [option, *map(canonical, value)]
        else:
            args += [option, canonical(value)]
    return args
