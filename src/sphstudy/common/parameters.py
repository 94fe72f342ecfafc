"""Parameter declarations and their checks, and the error a bad value raises: the leaf every other
module may import (numpy only).

A Case field declares its ``Parameter`` (unit, help, check, when it is used, how file names show
it), or a scene does (``declare``; ``Scene.parameters``); the checks here validate one value each and raise ``CaseError`` naming the parameter, the
value and what is allowed. ``canonical`` is the one text form of a value (file names, wildcards).
"""
import dataclasses
import math
import numbers
import re
from dataclasses import dataclass

import numpy as np

# A parameter named in a CaseError's template: <<name>>, or <<name=value>> for a setting.
_MARK = re.compile(r"<<(\w+)(?:=([^>]*))?>>")


class SceneEntryPointError(ImportError):
    """A scene entry point (group ``sphstudy.scenes``, ``scenes.ENTRY_POINT_GROUP``) that gives no
    usable scene; the message, one line, names the entry point and its distribution. Here, below
    the scenes, so that the command can report it when building the scene registry failed."""


class CaseError(ValueError):
    """A case parameter outside its allowed range.

    The message is a template naming parameters as <<name>> (or <<name=value>>), so each interface
    names them its own way: ``str()`` as config keys (``ghost``, ``ghost: false``), ``for_cli()`` as
    options of ``sphstudy run`` (``--ghost``, ``--no-ghost``). ``parameter``: the first one named.
    """

    def __init__(self, template):
        super().__init__(template)
        self.template = template
        first = _MARK.search(template)
        self.parameter = first.group(1) if first else None

    def __str__(self):
        return _MARK.sub(lambda m: m[1] if m[2] is None else f"{m[1]}: {m[2]}", self.template)

    def for_cli(self):
        """The message naming options of ``sphstudy run``."""
        return _MARK.sub(lambda m: cli_option(m[1], m[2]), self.template)


def cli_option(name, value=None):
    """The ``sphstudy run`` option of parameter ``name`` (set to ``value`` text, if given)."""
    option = "--" + name.replace("_", "-")
    if value in ("true", "false"):
        return option if value == "true" else "--no-" + option[2:]
    return option if value is None else f"{option} {value}"


def setting(name, value):
    """``name`` set to ``value`` as a CaseError template mark."""
    text = ("true" if value else "false") if isinstance(value, (bool, np.bool_)) else canonical(value)
    return f"<<{name}={text}>>"


# The smallest nonzero |temperature| (degree_Celsius), the reciprocal of the largest (1e100): the
# squares of the errors stay normal floats, where a subnormal Ti (1e-320) loses its digits.
TINY_TEMPERATURE = 1e-100
TINY_WHY = ("as |T| <= 1e100 keeps squares finite, |T| >= 1e-100 keeps them normal floats; a subnormal "
            "one (e.g. 1e-320) has lost its digits and gives another answer; choose another unit")

# canonical writes floats in scientific notation outside [SCIENTIFIC_BELOW, SCIENTIFIC_FROM).
SCIENTIFIC_BELOW, SCIENTIFIC_FROM = 1e-16, 1e16


def canonical(value):
    """The one text form of a parameter value used in file names and wildcards.

    Floats use the shortest decimal that round-trips (1.28, 0.001, 10), in scientific notation
    outside [1e-16, 1e16) (1e+100, not 101 digits, so every allowed value fits in a file name),
    booleans 0/1, tuples their items joined by '-'. It is injective: two different values never
    share a text.
    """
    if isinstance(value, (bool, np.bool_)):
        return str(int(value))
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        if value != 0.0 and math.isfinite(value) and not SCIENTIFIC_BELOW <= abs(value) < SCIENTIFIC_FROM:
            return np.format_float_scientific(float(value), trim="-")
        return np.format_float_positional(float(value), trim="-")
    if isinstance(value, tuple):
        return "-".join(canonical(v) for v in value)
    return str(value)


def _reader(convert, what):
    """A check's ``parse``: ``convert`` of the command-line text, or a ValueError saying it must be
    ``what``."""
    def parse(text):
        try:
            return convert(text)
        except ValueError:
            raise ValueError(f"{text!r}: must be {what}") from None
    return staticmethod(parse)


# The checks a parameter declares: each validates a value (raising CaseError naming the parameter)
# and returns it in its stored form, says what it allows (README table, --help) and reads the
# value's command-line text. ``needs``: parameters that must be checked before it.


@dataclass(frozen=True)
class Choice:
    """One of the names of a registry (a dict keyed by name)."""

    names: dict
    needs = ()

    def check(self, case, declared, value):
        name = declared.name
        if not isinstance(value, str) or value not in self.names:
            raise CaseError(f"<<{name}>> = {value!r}: unknown; choose one of {', '.join(sorted(self.names))}")
        return value

    def allowed(self):
        return ", ".join(self.names)

    parse = staticmethod(str)


@dataclass(frozen=True)
class Flag:
    """True or false (1 / 0 accepted)."""

    needs = ()

    def check(self, case, declared, value):
        name = declared.name
        if value not in (True, False) or isinstance(value, str):
            raise CaseError(f"<<{name}>> = {value!r}: must be true or false (or 1 / 0)")
        return bool(value)

    def allowed(self):
        return "true, false"


@dataclass(frozen=True)
class Whole:
    """A whole number in [low, limit) (limit None: no bound); ``why`` ends the message."""

    low: int
    limit: int = None
    why: str = ""
    needs = ()

    def check(self, case, declared, value):
        name = declared.name
        if not (isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
                and self.low <= value and (self.limit is None or value < self.limit)):
            raise CaseError(f"<<{name}>> = {value!r}: must be a whole number {self.allowed()} ({self.why})")
        return int(value)

    def allowed(self):
        return f">= {self.low}" if self.limit is None else f"in [{self.low}, 2**{int(math.log2(self.limit))})"

    parse = _reader(int, "a whole number")


@dataclass(frozen=True)
class Number:
    """A number (not text, not a boolean) within (low, high), each end open unless closed_...,
    stored as a float. ``low`` may depend on other parameters: a function of the case, then named
    ``low_text`` and checked after ``needs``. ``nonzero``: why 0 is refused, if it is. ``smallest``:
    nonzero magnitudes below it are refused (``why_smallest`` says why)."""

    low: float
    high: float = math.inf
    closed_below: bool = False
    closed_above: bool = False
    why: str = ""
    low_text: str = None
    needs: tuple = ()
    nonzero: str = ""
    smallest: float = 0.0
    why_smallest: str = ""

    def check(self, case, declared, value):
        name = declared.name
        low = self.low(case) if callable(self.low) else self.low
        number = float(value) if is_number(value) else math.nan
        inside = ((low <= number if self.closed_below else low < number)
                  and (number <= self.high if self.closed_above else number < self.high))
        if not inside:
            unit = f" ({declared.unit})" if declared.unit not in ("", "1") else ""
            reason = f": {self.why}" if self.why else ""
            raise CaseError(f"<<{name}>> = {value!r}: {self._range(f'{low:g}')}{unit}{reason}")
        if self.nonzero and number == 0.0:
            raise CaseError(f"<<{name}>> = {value!r}: {self.nonzero}, so {name} must not be 0")
        if number != 0.0 and abs(number) < self.smallest:
            raise CaseError(f"<<{name}>> = {value!r}: a nonzero |{name}| must be >= {self.smallest:g}"
                            f"{': ' + self.why_smallest if self.why_smallest else ''}")
        return number

    def _range(self, low):
        if not math.isfinite(self.high):
            return f"must be a finite number > {low}"
        return f"allowed range is {self._interval(low)}"

    def _interval(self, low):
        return f"{'[' if self.closed_below else '('}{low}, {self.high:g}{']' if self.closed_above else ')'}"

    def allowed(self):
        low = self.low_text or f"{self.low:g}"
        text = self._interval(low) if math.isfinite(self.high) else f"> {low}"
        if self.smallest:
            text += f", magnitude >= {self.smallest:g}" + ("" if self.nonzero else " or 0")
        return text + (", not 0" if self.nonzero else "")

    parse = _reader(float, "a number")



@dataclass(frozen=True)
class NumberOrRule(Number):
    """A ``Number``, or the name of a rule (``rules``: {name: what it chooses}) that picks the
    value when the case runs."""

    rules: dict = None

    def check(self, case, declared, value):
        if isinstance(value, str):
            if value not in self.rules:
                raise CaseError(f"<<{declared.name}>> = {value!r}: must be a number > 0 (s) or one of "
                                f"{', '.join(map(repr, self.rules))}")
            return value
        return super().check(case, declared, value)

    def allowed(self):
        return f"{super().allowed()}, or " + ", ".join(self.rules)

    def parse(self, text):
        try:
            return text if text in self.rules else float(text)
        except ValueError:
            raise ValueError(f"{text!r}: must be a number or one of {', '.join(self.rules)}") from None


@dataclass(frozen=True)
class Times:
    """Output times in (0, t_end] (t_end is always one); None: the case's ``default_times()``."""

    needs = ("t_end",)

    def check(self, case, declared, value):
        name = declared.name
        if value is None:
            times = list(case.default_times())
        else:
            given = list(np.atleast_1d(np.asarray(value, dtype=object)).ravel())
            if not given:
                raise CaseError(f"<<{name}>> = {value!r}: no output times; give at least one in "
                                f"(0, t_end] or leave {name} out (the paper's times up to t_end)")
            if not all(is_number(t) for t in given):
                raise CaseError(f"<<{name}>> = {value!r}: must be a list of numbers (s), not text "
                                "or true/false")
            times = [float(t) for t in given]
        for t in times:
            if not (math.isfinite(t) and 0.0 < t <= case.t_end):
                raise CaseError(f"<<{name}>>: {t!r} s is outside (0, t_end = {case.t_end!r} s]")
        return tuple(sorted(set(times) | {case.t_end}))

    def allowed(self):
        return "in (0, t_end]"

    parse = staticmethod(Number.parse)


@dataclass(frozen=True)
class Parameter:
    """One Case parameter: its unit ('' for names, flags and counts, '1' for ratios), help text,
    check, a condition without which it changes nothing (``used_only_if``: (test of the case,
    the condition as message text)), whether file names hold it (``in_name``) and as what text
    (``tag``), the default's words where its value does not say it (``default_text``), and for a
    scene's parameter the common one it follows in Case's field order and so in file names
    (``follows``; None: after them all). ``default``: the value of the declaration (a scene's
    defaults may differ, ``Scene.defaults``); ``name``: the Case field's."""

    unit: str
    help: str
    check: object
    used_only_if: tuple = None
    in_name: bool = True
    tag: str = None
    default_text: str = None
    follows: str = None
    name: str = None
    default: object = None

    @property
    def shown_default(self):
        """The default as README and --help show it."""
        if self.default_text is not None:
            return self.default_text
        if isinstance(self.default, bool):
            return "true" if self.default else "false"
        return canonical(self.default)


class _Unset:
    """The value of a Case field the caller did not give: ``Case`` replaces it by the default for
    its scene and method (``Case.default``), so a scene's own defaults apply only where nothing was
    given, and a value given explicitly is checked as given."""

    def __repr__(self):
        return "<default>"


UNSET = _Unset()


def declare(default, unit, help, check, **details):
    """The ``Parameter`` (see there) with ``default``, the value a scene or method that declares
    none of its own takes."""
    return Parameter(unit, help, check, default=default, **details)


def parameter(default, unit, help, check, **details):
    """A Case field declaring its ``Parameter`` (``declare``): not given, it is ``UNSET``."""
    return dataclasses.field(default=UNSET, metadata={"parameter": declare(default, unit, help, check,
                                                                           **details)})



def is_number(value):
    """A real number, not text and not a boolean (YAML's true is Python's 1)."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))

