"""YAML read strictly: duplicate keys refused, and plain scalars that YAML 1.1 (PyYAML, Snakemake)
and YAML 1.2 read differently (021: octal 17 in 1.1; 1:00: base 60; yes / no / on / off: booleans;
1_000, 1e-3: text in 1.1; 0o17, ...), so that a study config means the same to every reader of it
(``configs.read_config`` and the ``--config`` values of ``configs.read_configs``)."""
import math
import re

import yaml


class StrictYamlError(ValueError):
    """YAML the strict reading refuses; the message is one line, starting ``line <number>: ``."""


class StrictLoader(yaml.SafeLoader):
    """PyYAML's safe loader that refuses duplicate keys, and plain scalars that YAML 1.1 and 1.2
    read differently (see the module). Raises StrictYamlError naming the line."""

    def construct_mapping(self, node, deep=False):
        first = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in first:
                raise StrictYamlError(f"line {key_node.start_mark.line + 1}: duplicate key {key!r} "
                                      f"(first at line {first[key]}); give each key once")
            first[key] = key_node.start_mark.line + 1
        return super().construct_mapping(node, deep=deep)

    def construct_object(self, node, deep=False):
        value = super().construct_object(node, deep=deep)
        if isinstance(node, yaml.ScalarNode) and node.style is None:  # plain: resolved by its text
            _check_core(node, value)
        return value


def load(text):
    """The data of the YAML ``text``, read by StrictLoader: StrictYamlError for what it refuses,
    yaml.YAMLError for text that is not YAML."""
    return yaml.load(text, Loader=StrictLoader)


# YAML 1.2 core schema: how it reads a plain scalar (null, bool, int, float; the rest is text).
_CORE = (
    (re.compile(r"null|Null|NULL|~|"), lambda text: None),
    (re.compile(r"true|True|TRUE|false|False|FALSE"), lambda text: text.lower() == "true"),
    (re.compile(r"[-+]?[0-9]+"), int),
    (re.compile(r"0o[0-7]+"), lambda text: int(text[2:], 8)),
    (re.compile(r"0x[0-9a-fA-F]+"), lambda text: int(text[2:], 16)),
    (re.compile(r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?"), float),
    (re.compile(r"[-+]?\.(inf|Inf|INF)"), lambda text: float(text.replace(".", ""))),
    (re.compile(r"\.nan|\.NaN|\.NAN"), lambda text: math.nan),
)


def _core_reading(text):
    return next((read(text) for pattern, read in _CORE if pattern.fullmatch(text)), text)


def _check_core(node, value):
    """Raise StrictYamlError if YAML 1.2 reads the plain scalar ``node`` other than as ``value``."""
    core = _core_reading(node.value)
    if type(core) is type(value) and (core == value or core != core and value != value):
        return
    raise StrictYamlError(f"line {node.start_mark.line + 1}: {node.value} is read as {value!r} by "
                          f"YAML 1.1 (PyYAML, Snakemake) but as {core!r} by YAML 1.2; write it so both "
                          f"read it alike (e.g. 21, 0.001, 1.0e-3, 60.0, true) or quote it as text")
