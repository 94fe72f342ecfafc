"""Study configs: a YAML file or mapping read strictly (``strict_yaml``), checked against
params/schema.yaml, and every case built (``load_study``), so that a bad config stops with one
line before any job runs.

The Snakefile imports this module to plan a study, so it imports neither xarray, pandas nor
matplotlib (a test checks). The format is in the README ("The study") and params/schema.yaml.
"""
import difflib
import itertools
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import jsonschema
import numpy as np
import yaml

from ..cases.case import PARAMETERS, Case
from ..common.parameters import CaseError, canonical
from . import strict_yaml
from .figures import FIGURES, PAPER_FIGURES, check_figures
from ..scenes import SCENES

# Keys of an extra case that describe it for reports and are not passed to Case.
NOTE_KEYS = ("expect", "note")


class ConfigError(CaseError):
    """A study config that does not describe valid cases (a CaseError, so the CLI prints one line)."""


# The most cases a config may name, counted before any is built: a tiny range step or a YAML alias
# bomb stops with one line instead of filling the memory.
MAX_CASES = 20000
# The most values (YAML nodes, aliases followed) a config may hold.
MAX_VALUES = 100000
# Top-level keys of a config; Snakemake's execution settings (Snakefile) are read there, not here.
KEYS = ("name", "grid", "grids", "fixed", "cases", "figures", "optimise")


def read_config(path):
    """The config in the YAML file ``path`` (``strict_yaml``, UTF-8); ConfigError in one line if it is
    missing, not UTF-8 text, or not YAML."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"config = {str(path)!r}: no such file")
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as error:
        raise ConfigError(f"config = {str(path)!r}: not UTF-8 text (byte {error.start}); save it "
                          "as UTF-8") from None
    if "\0" in text:
        raise ConfigError(f"config = {str(path)!r}: a binary file, not YAML text")
    return read_config_text(text, where=f"config = {str(path)!r}")


def read_config_text(text, where="config"):
    """The YAML ``text`` read strictly (``strict_yaml``); ConfigError in one line if it is not YAML
    or the strict reading refuses it."""
    try:
        return strict_yaml.load(text)
    except strict_yaml.StrictYamlError as error:
        raise ConfigError(f"config {error}") from None
    except yaml.MarkedYAMLError as error:
        mark = error.problem_mark
        line = f" line {mark.line + 1}" if mark is not None else ""
        raise ConfigError(f"{where}:{line} not YAML: {error.problem}") from None
    except yaml.YAMLError as error:
        raise ConfigError(f"{where}: not YAML: {' '.join(str(error).split())}") from None


def read_configs(paths, overrides=None):
    """The config the Snakefile runs: the YAML files ``paths`` (its --configfile, in order) read
    strictly and merged as Snakemake merges them (a mapping updates a mapping key by key), then the
    ``overrides`` of --config KEY=VALUE on top. Snakemake hands the overrides over as it parsed
    them: a number or true/false, text, or (for a value in braces or brackets) YAML whose every
    scalar is text; text is read here as YAML 1.2 (``strict_yaml``), so that grid={n: [21]} gives
    the number 21, as the same line in a file would."""
    config = {}
    for path in paths:
        _merge(config, read_config(path), str(path))
    for key, value in (overrides or {}).items():
        _merge(config, {key: _override(key, value)}, f"--config {key}")
    return config


def _merge(config, other, where):
    if not isinstance(other, Mapping):
        raise ConfigError(f"config = {where!r}: must be a mapping with the keys name, grid or cases, "
                          "fixed, figures")
    for key, value in other.items():
        if isinstance(value, Mapping) and isinstance(config.get(key), Mapping):
            config[key] = dict(config[key])
            _merge(config[key], value, where)
        else:
            config[key] = value


def _override(key, value):
    """A --config value as Snakemake parsed it, its text read strictly (see ``read_configs``)."""
    if isinstance(value, str):
        return read_config_text(value, where=f"--config {key}={value}") if value.strip() else value
    if isinstance(value, Mapping):
        return {_override(key, k): _override(key, v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_override(key, v) for v in value]
    return value


def _count_values(value, budget=MAX_VALUES):
    """Raise ConfigError if ``value`` holds more than ``budget`` values, aliases counted each time
    they appear (what checking and expanding it would visit)."""
    stack, seen = [value], 0
    while stack:
        item = stack.pop()
        seen += 1
        if seen > budget:
            raise ConfigError(f"config: more than {budget} values (YAML aliases repeated?); a config "
                              "lists its cases' values, at most this many")
        if isinstance(item, Mapping):
            stack.extend(item.keys())
            stack.extend(item.values())
        elif isinstance(item, (list, tuple)):
            stack.extend(item)


@dataclass(frozen=True)
class Study:
    """A validated config: its name, its cases in config order (no duplicates), the swept axes
    (the grid's parameters, then any other that varies between cases), the notes of extra cases
    by case name, the figures to make, and whether to refine the optimum by root finding."""

    name: str
    cases: tuple
    axes: tuple
    notes: dict
    figures: tuple
    optimise: bool = False
    grid: tuple = ()  # names of the grid's cases, when extra cases are listed beside a grid
    grid_axes: tuple = ()  # the axes of the grid's cases (the table's dimensions, the figures')

    @property
    def times(self):
        """Every output time of the study (s), ascending."""
        return tuple(sorted({t for case in self.cases for t in case.times}))


def load_study(config, schema=None):
    """The Study of ``config`` (a mapping, or the path of a YAML file, read strictly: ``strict_yaml``).

    With ``schema`` (a JSON schema file, e.g. params/schema.yaml) the config's structure is checked
    first; then every case is built, so an unknown parameter, a bad value, a study without cases
    or a figure its grid cannot make stops here, before any job starts. Raises ConfigError with
    one line naming the key.
    """
    if not isinstance(config, Mapping):
        config = read_config(config)
    if not isinstance(config, Mapping):
        raise ConfigError(f"config = {_short(config)}: must be a mapping with the keys name, grid or "
                          "cases, fixed, figures")
    _count_values(config)
    _check_keys(config)
    if schema is not None:
        check_schema(config, schema)
    if "name" not in config:
        raise ConfigError("config: no name (the study's folder, results/<name>/)")
    _check_name(config["name"])
    for section in ("grid", "fixed"):
        if section in config and not isinstance(config[section], Mapping):
            raise ConfigError(f"{section} = {_short(config[section])}: must be a mapping of Case "
                              "parameters to values")
    if not isinstance(config.get("cases") or [], list) or not all(
            isinstance(extra, Mapping) for extra in config.get("cases") or []):
        raise ConfigError(f"cases = {_short(config['cases'])}: must be a list of mappings of Case "
                          "parameters, one per extra case")
    if not isinstance(config.get("grids") or [], list) or not all(
            isinstance(spec, Mapping) for spec in config.get("grids") or []):
        raise ConfigError(f"grids = {_short(config['grids'])}: must be a list of grids, each a mapping "
                          "of Case parameters to their values (grids: [{n: [21, 41]}] for one)")
    fixed = dict(config.get("fixed") or {})
    _check_names("fixed", fixed)
    entries = []  # (where, parameters, sections naming them, notes)
    grids = [("grid", config["grid"])] if "grid" in config else []
    grids += [(f"grids[{k}]", spec) for k, spec in enumerate(config.get("grids") or [])]
    total = 0
    for where, spec in grids:
        if not spec:
            raise ConfigError(f"{where} = {{}}: must name at least one Case parameter to sweep")
        _check_names(where, spec)
        counts = {name: _grid_count(name, values) for name, values in spec.items()}
        total += math.prod(counts.values())
        if total > MAX_CASES:
            raise ConfigError(f"{where}: {' x '.join(map(str, counts.values()))} = "
                              f"{math.prod(counts.values())} cases, {total} with the grids before it, "
                              f"above the limit of {MAX_CASES} (configs.MAX_CASES); split the study or "
                              "widen the steps")
        grid = {name: _grid_values(name, values) for name, values in spec.items()}
        for values in itertools.product(*grid.values()):
            parameters = {**fixed, **dict(zip(grid, values))}
            entries.append((where, parameters, [(where, grid), ("fixed", fixed)], {}))
    for i, extra in enumerate(config.get("cases") or []):
        where = f"cases[{i}]"
        own = {key: value for key, value in extra.items() if key not in NOTE_KEYS}
        _check_names(where, own)
        note = {key: extra[key] for key in NOTE_KEYS if key in extra}
        entries.append((where, {**fixed, **own}, [(where, own), ("fixed", fixed)], note))
    if not entries:
        raise ConfigError("config: no cases (grid and cases are empty or missing)")
    cases, notes, in_grid = {}, {}, {}
    for where, parameters, sections, note in entries:
        case = _build(where, parameters, sections)
        cases.setdefault(case.name(), case)
        if where.startswith("grid"):
            in_grid.setdefault(case.name(), case)
        if note:
            notes[case.name()] = note
    swept = list(dict.fromkeys(name for _, spec in grids for name in spec))
    axes = _axes(swept, cases.values())
    # A grid with extra cases beside it: the grid's part keeps its dimensions and its figures, the
    # extra cases are listed beside it (sphstudy.study.table).
    part = in_grid if in_grid and len(in_grid) < len(cases) else cases
    grid_axes = _axes(swept, part.values())
    if not fills_product([[getattr(c, a) for c in part.values()] for a in grid_axes]):
        grid_axes = []
    if "figures" in config and not isinstance(config["figures"], (list, tuple)):
        raise ConfigError(f"figures = {config['figures']!r}: must be a list of figure names "
                          f"([{config['figures']!r}] for one)")
    moving = {SCENES[case.scene].moving for case in cases.values()}
    if "figures" in config:
        figures = tuple(config["figures"])
        try:
            check_figures(figures, grid_axes, "this study", moving)
        except CaseError as error:
            raise ConfigError(str(error)) from None
    else:  # the paper's figures that its grid can make, for its scenes
        figures = tuple(name for name in PAPER_FIGURES if set(FIGURES[name].needs) <= set(grid_axes)
                        and all(FIGURES[name].moving in (None, m) for m in moving))
    optimise = config.get("optimise", False)
    if not isinstance(optimise, bool):  # 'false', quoted, is text, which bool() reads as true
        raise ConfigError(f"optimise = {_short(optimise)}: must be true or false, unquoted")
    if optimise and "h_over_dx" not in grid_axes:
        raise ConfigError("optimise: true needs a grid over h_over_dx (the brackets it refines)")
    return Study(config["name"], tuple(cases.values()), tuple(axes), notes, figures, optimise,
                 tuple(part) if part is in_grid else (), tuple(grid_axes))


def _axes(swept, cases):
    """The grids' parameters (``swept``), then every other parameter that varies between ``cases``."""
    cases = list(cases)
    return list(swept) + [name for name in PARAMETERS
                          if name not in swept and len({getattr(case, name) for case in cases}) > 1]


def fills_product(columns):
    """Whether cases, given as one column of values per axis, are the Cartesian product of their
    axes' values (a grid), each combination once."""
    count = len(columns[0]) if columns else 0
    distinct = [len({canonical(v) if isinstance(v, tuple) else v for v in column}) for column in columns]
    return bool(columns) and math.prod(distinct) == count




def check_schema(config, schema):
    """Raise ConfigError for the deepest place where ``config`` breaks the JSON schema in the YAML
    file ``schema``, in one line: where, the value, and what the schema's description allows."""
    validator = jsonschema.Draft202012Validator(yaml.safe_load(Path(schema).read_text()))
    error = _deepest(list(validator.iter_errors(config)))
    if error is None:
        return
    where = "/".join(map(str, error.absolute_path))
    description = error.schema.get("description") if isinstance(error.schema, dict) else None
    if not where:  # a required key names itself; the other rules of the whole config say what they need
        raise ConfigError(f"config: {error.message}" if error.validator == "required" or description is None
                          else f"config: must have {description}")
    if description is None:
        raise ConfigError(f"{where}: {error.message}")
    raise ConfigError(f"{where} = {error.instance!r}: must be {description}")


def _deepest(errors):
    """The error deepest in the config; into an anyOf's alternatives only where they go deeper."""
    if not errors:
        return None
    error = max(errors, key=lambda e: len(e.absolute_path))
    inner = _deepest(list(error.context or []))
    return inner if inner is not None and len(inner.absolute_path) > len(error.absolute_path) else error


def expand_range(start, stop, step):
    """start, start + step, ... up to stop (included when reached, as MATLAB's start:step:stop),
    each rounded to the decimals written in the three numbers, so 0.8 + 0.01 k reads 0.81, not
    0.8100000000000001. Whole numbers give ints."""
    count = math.floor((stop - start) / step + 1e-9) + 1
    if all(isinstance(v, int) and not isinstance(v, bool) for v in (start, stop, step)):
        return [start + k * step for k in range(count)]
    digits = max(_decimals(v) for v in (start, stop, step))
    return [round(start + k * step, digits) for k in range(count)]


def _decimals(value):
    text = np.format_float_positional(float(value), trim="-")
    return len(text.partition(".")[2])


def _grid_count(name, spec):
    """How many values the grid entry ``spec`` gives, counted without expanding a range."""
    if isinstance(spec, (list, tuple)):
        if not spec:
            raise ConfigError(f"grid/{name} = []: must list at least one value")
        return len(spec)
    if not isinstance(spec, Mapping):
        raise ConfigError(f"grid/{name} = {_short(spec)}: must be a list of values, e.g. [{_short(spec)}], "
                          "or a range {start, stop, step}")
    if set(spec) != {"start", "stop", "step"}:
        raise ConfigError(f"grid/{name} = {_short(spec)}: a range has exactly the keys start, stop, step")
    start, stop, step = (spec[key] for key in ("start", "stop", "step"))
    for key, value in spec.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ConfigError(f"grid/{name}/{key} = {_short(value)}: must be a finite number")
    if not step > 0:
        raise ConfigError(f"grid/{name}/step = {step!r}: must be > 0")
    count = (stop - start) / step + 1
    if not count < MAX_CASES + 1:
        raise ConfigError(f"grid/{name} = {dict(spec)!r}: about {count:.3g} values, above the limit "
                          f"of {MAX_CASES} cases (configs.MAX_CASES); widen the step")
    return max(0, math.floor((stop - start) / step + 1e-9) + 1)


def _grid_values(name, spec):
    if isinstance(spec, (str, bytes)) or not isinstance(spec, (Mapping, list, tuple)):
        raise ConfigError(f"grid/{name} = {spec!r}: must be a list of values ([{spec!r}] for one) or "
                          "start/stop/step")
    if not isinstance(spec, Mapping):
        return list(spec)
    values = expand_range(spec["start"], spec["stop"], spec["step"])
    if not values:
        raise ConfigError(f"grid/{name} = {dict(spec)!r}: the range is empty (start > stop)")
    return values


def _short(value, limit=60):
    """repr(value), cut to ``limit`` characters."""
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _check_keys(config):
    """Raise ConfigError naming a top-level key that is not a config key: a misspelling (with the
    key meant), a Case parameter given alone (it goes under fixed), or Snakemake's __use_yte__
    (templating runs code; configs the package reads are data)."""
    for key in config:
        if key in KEYS:
            continue
        if key == "__use_yte__":
            raise ConfigError("config: __use_yte__ is refused: a YTE template is code that Snakemake "
                              "runs, and a study config is data (docs/study.md, \"Configs\")")
        if key in PARAMETERS:
            raise ConfigError(f"config: {key!r} is a Case parameter, not a config key: put it under "
                              f"fixed (fixed: {{{key}: ...}}, or --config 'fixed={{{key}: ...}}')")
        close = difflib.get_close_matches(str(key), KEYS, n=1)
        hint = f"did you mean {close[0]}? " if close else ""
        raise ConfigError(f"config: unknown key {_short(key)} ({hint}keys: {', '.join(KEYS)})")


# A study name reaches file paths and shell commands: the whole text must match (re.fullmatch,
# not the schema's search, whose $ also matches before a final newline).
NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}")


def _check_name(name):
    if not isinstance(name, str) or not NAME.fullmatch(name) or name in ("cases", "logs", "benchmarks"):
        raise ConfigError(f"name = {_short(name)}: must be a folder name of 1 to 64 letters, digits, "
                          "'_', '.', '-' (starting with a letter or digit; not cases, logs or benchmarks)")


def _check_names(section, parameters):
    for name in parameters:
        if name not in PARAMETERS:
            close = difflib.get_close_matches(name, PARAMETERS, n=1)
            hint = f"did you mean {close[0]}? " if close else ""
            raise ConfigError(f"{section}: unknown parameter {name!r} ({hint}Case parameters: "
                              f"{', '.join(PARAMETERS)})")


def _build(where, parameters, sections):
    """Case(**parameters); a CaseError is reported at the section holding the named parameter."""
    try:
        return Case(**parameters)
    except CaseError as error:
        section = next((label for label, given in sections if error.parameter in given), where)
        raise ConfigError(f"{section}: {error.template}") from None

