"""``Case``: the validated, immutable description of one run, and its canonical file name.

Each parameter is declared once, on its Case field (``parameter``: unit, help, check, when it is
used, how file names show it); validation, the ``sphstudy run`` options, file names and the
README's table (``parameter_table``, ``python -m sphstudy.case --markdown``) derive from that.
Every parameter is checked when a Case is made; a bad one raises ``CaseError`` naming the
parameter, the value and what is allowed. Units follow SPEC: cm, s, degree_Celsius, cm2 s-1.
"""
import copy
import dataclasses
import math
import numbers
import os
import re
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from .integrators import INTEGRATORS, implicit_integrators
from .kernels import KERNELS
from .laplacians import LAPLACIANS
from .operator import METHODS
from .scenes import SCENE_PARAMETERS, SCENES

# The paper's output times (s); with times=None a case reports those up to t_end, and t_end.
PAPER_TIMES = (1.0, 4.0, 8.0)
# Output times and t_end must be whole multiples of dt within this fraction of dt (SPEC).
STEP_TOLERANCE = 1e-9
# More steps than this (t_end / dt) are refused unless allow_large: days of stepping.
MAX_STEPS = 1e8
# Never more steps than this, allowed or not: step numbers must be exact in a float64 (2^53).
STEP_COUNT_LIMIT = 2.0**53
# Memory estimate: bytes per particle pair while the operator is assembled (two int64 indices and
# five float64 arrays: offsets, distance, kernel derivative, weight), and per output field value
# (T, T_exact and error, float64 each).
BYTES_PER_PAIR = 2 * 8 + 5 * 8
BYTES_PER_FIELD_VALUE = 3 * 8
# The five-point operator's spectral radius is 8 alpha / dx^2; it stands for SPH's in the step
# count estimate of a dt rule (the exact limit is only known once the operator is built).
SPECTRAL_RADIUS_DX2_OVER_ALPHA = 8.0


# dt given as a rule, resolved when the case runs (README "Stability", "Speed against error").
DT_RULES = {
    "auto": "dt_fraction of the exact stability limit",
    "accurate": "the largest step whose time error stays below the space error (implicit integrators)",
}

# A parameter named in a CaseError's template: <<name>>, or <<name=value>> for a setting.
_MARK = re.compile(r"<<(\w+)(?:=([^>]*))?>>")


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


def canonical(value):
    """The one text form of a parameter value used in file names and wildcards.

    Floats use the shortest decimal that round-trips (1.28, 0.001, 10), booleans 0/1, tuples
    their items joined by '-'. It is injective: two different values never share a text.
    """
    if isinstance(value, (bool, np.bool_)):
        return str(int(value))
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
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

    def check(self, case, name, value):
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

    def check(self, case, name, value):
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

    def check(self, case, name, value):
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
    ``low_text`` and checked after ``needs``. ``nonzero``: why 0 is refused, if it is."""

    low: float
    high: float = math.inf
    closed_below: bool = False
    closed_above: bool = False
    why: str = ""
    low_text: str = None
    needs: tuple = ()
    nonzero: str = ""

    def check(self, case, name, value):
        low = self.low(case) if callable(self.low) else self.low
        number = float(value) if _is_number(value) else math.nan
        inside = ((low <= number if self.closed_below else low < number)
                  and (number <= self.high if self.closed_above else number < self.high))
        if not inside:
            unit = f" ({PARAMETERS[name].unit})" if PARAMETERS[name].unit not in ("", "1") else ""
            reason = f": {self.why}" if self.why else ""
            raise CaseError(f"<<{name}>> = {value!r}: {self._range(f'{low:g}')}{unit}{reason}")
        if self.nonzero and number == 0.0:
            raise CaseError(f"<<{name}>> = {value!r}: {self.nonzero}, so {name} must not be 0")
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
        return text + (", not 0" if self.nonzero else "")

    parse = _reader(float, "a number")


@dataclass(frozen=True)
class NumberOrRule(Number):
    """A ``Number``, or the name of a rule (``rules``: {name: what it chooses}) that picks the
    value when the case runs; 'accurate' only for the implicit integrators."""

    rules: dict = None
    needs: tuple = ("integrator",)

    def check(self, case, name, value):
        if isinstance(value, str):
            if value not in self.rules:
                raise CaseError(f"<<{name}>> = {value!r}: must be a number > 0 (s) or one of "
                                f"{', '.join(map(repr, self.rules))}")
            implicit = implicit_integrators()
            if value == "accurate" and case.integrator not in implicit:
                raise CaseError(f"<<{name}>> = 'accurate' with integrator {case.integrator}: only for "
                                f"the implicit integrators ({', '.join(implicit)}); an explicit step is "
                                f"bounded by stability, use {setting(name, 'auto')}")
            return value
        return super().check(case, name, value)

    def allowed(self):
        return f"{super().allowed()}, or " + ", ".join(self.rules)

    def parse(self, text):
        try:
            return text if text in self.rules else float(text)
        except ValueError:
            raise ValueError(f"{text!r}: must be a number or one of {', '.join(self.rules)}") from None


@dataclass(frozen=True)
class Times:
    """Output times in (0, t_end] (t_end is always one); None: the paper's times up to t_end."""

    needs = ("t_end", "scene", "alpha", *SCENE_PARAMETERS)

    def check(self, case, name, value):
        if value is None:
            times = list(default_times(case.t_end))
        else:
            given = list(np.atleast_1d(np.asarray(value, dtype=object)))
            if not all(_is_number(t) for t in given):
                raise CaseError(f"<<{name}>> = {value!r}: must be a list of numbers (s), not text "
                                "or true/false")
            times = [float(t) for t in given]
        for t in times:
            if not (math.isfinite(t) and 0.0 < t <= case.t_end):
                raise CaseError(f"<<{name}>>: {t!r} s is outside (0, t_end = {case.t_end!r} s]")
        shortest = SCENES[case.scene].shortest_time(case)
        if min(times) < shortest:
            raise CaseError(f"<<{'t_end' if min(times) == case.t_end else name}>>: {min(times)!r} s is "
                            "shorter than the exact solution's series can be summed for with the size "
                            f"and alpha of this case (t >= {shortest:.3g} s)")
        return tuple(sorted(set(times) | {case.t_end}))

    def allowed(self):
        return "in (0, t_end]"

    parse = staticmethod(Number.parse)


@dataclass(frozen=True)
class Parameter:
    """One Case parameter: its unit ('' for names, flags and counts, '1' for ratios), help text,
    check, a condition without which it changes nothing (``used_only_if``: (test of the case,
    the condition as message text)), whether file names hold it (``in_name``) and as what text
    (``tag``), and the default's words where its value does not say it (``default_text``).
    ``name`` and ``default`` come from the Case field declaring it (its annotation: the type)."""

    unit: str
    help: str
    check: object
    used_only_if: tuple = None
    in_name: bool = True
    tag: str = None
    default_text: str = None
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


def parameter(default, unit, help, check, **details):
    """A Case field declaring its ``Parameter`` (see there) with ``default``."""
    return dataclasses.field(default=default, metadata={"parameter": Parameter(unit, help, check, **details)})


def physical_memory():
    """This machine's memory (bytes)."""
    return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")


@dataclass(frozen=True)
class Case:
    """One run of the study. Defaults: the paper's optimum, 41 x 41 particles, Euler, dt = 1 ms.

    Each field declares its parameter (``parameter``): validation, the command line's options and
    help, file names and the README's table (``parameter_table``) all come from these declarations.
    """

    scene: str = parameter(next(iter(SCENES)), "", "benchmark scene", Choice(SCENES))
    method: str = parameter("sph", "", "spatial method (fd: five-point finite differences with each wall's rule)",
                            Choice(METHODS))
    n: int = parameter(41, "", "particles across the scene's width (x), dx = width / (n - 1)",
                       Whole(3, why="particles along x"))
    # Above 8 a particle has over 800 neighbours; no study needs that.
    h_over_dx: float = parameter(
        1.28, "1", "smoothing length h / dx",
        Number(lambda case: 1.0 / KERNELS[case.kernel].support_factor, 8.0, closed_above=True,
               why="the kernel's support must exceed dx to reach any neighbour",
               low_text="1 / kernel support factor", needs=("kernel",)),
        tag="h")
    # A smoothing length that varies in space (smoothing.py): h_wall_ratio h at the walls, h from
    # h_blend dx inside on. Above 4 the walls' supports would dwarf the interior's.
    h_wall_ratio: float = parameter(
        1.0, "1", "smoothing length at the walls / h in the interior (h_over_dx), blended over "
        "h_blend; 1: constant h. The walls' h/dx must exceed 1 / kernel support factor too",
        Number(0.0, 4.0, closed_above=True), tag="hw")
    h_blend: float = parameter(
        4.0, "1", "width (in dx) over which the smoothing length blends from the walls' to the interior's",
        Number(0.0), used_only_if=(lambda case: case.h_wall_ratio != 1.0, "<<h_wall_ratio>> != 1"),
        tag="blend")
    ghost: bool = parameter(True, "", "ghost (virtual) particles at the walls", Flag())
    kernel: str = parameter("cubic_spline", "", "smoothing kernel", Choice(KERNELS))
    laplacian: str = parameter("brookshaw", "", "SPH Laplacian", Choice(LAPLACIANS))
    integrator: str = parameter("euler", "", "time integrator", Choice(INTEGRATORS))
    dt: float | str = parameter(
        0.001, "s", "time step, or a rule: " + "; ".join(f"{k}: {v}" for k, v in DT_RULES.items()),
        NumberOrRule(0.0, rules=DT_RULES))
    t_end: float = parameter(8.0, "s", "end time", Number(0.0))
    times: tuple[float, ...] | None = parameter(None, "s", "output times (t_end is always one)", Times(),
                                                default_text="1 4 8 up to t_end")
    # Lengths 10 nm to 10 km and diffusivities 1e-8 to 1e8 cm2 s-1 (gases, liquids and solids lie
    # within 1e-4 .. 10): inside them dx^2, alpha / dx^2 and the kernel's 1 / h^3 stay far from
    # floating-point underflow and overflow at any n memory allows.
    L: float = parameter(10.0, "cm", "plate length along x",
                         Number(1e-6, 1e6, closed_below=True, closed_above=True))
    H: float = parameter(10.0, "cm", "plate height along y, a whole multiple of dx",
                         Number(1e-6, 1e6, closed_below=True, closed_above=True))
    R: float = parameter(5.0, "cm", "disk radius", Number(1e-6, 1e6, closed_below=True, closed_above=True))
    alpha: float = parameter(1.0, "cm2 s-1", "thermal diffusivity",
                             Number(1e-8, 1e8, closed_below=True, closed_above=True))
    # |Ti| and |Tb| up to 1e100, so that Ti - Tb and the error's squares stay finite.
    Ti: float = parameter(100.0, "degree_Celsius", "initial temperature",
                          Number(-1e100, 1e100, closed_below=True, closed_above=True,
                                 nonzero="errors are in percent of Ti"))
    Tb: float = parameter(0.0, "degree_Celsius", "wall temperature",
                          Number(-1e100, 1e100, closed_below=True, closed_above=True))
    # The convective walls' data (scene convective_plate; the scene bounds the Biot number hc L / k).
    k: float = parameter(1.0, "W cm-1 K-1", "thermal conductivity (convective walls)",
                         Number(1e-6, 1e6, closed_below=True, closed_above=True))
    hc: float = parameter(0.1, "W cm-2 K-1", "heat transfer coefficient of the convective walls",
                          Number(1e-6, 1e6, closed_below=True, closed_above=True))
    T_inf: float = parameter(0.0, "degree_Celsius", "ambient temperature of the convective walls",
                             Number(-1e100, 1e100, closed_below=True, closed_above=True))
    dt_fraction: float = parameter(0.5, "1", "with dt auto, dt is this fraction of the exact stability limit",
                                   Number(0.0), used_only_if=(lambda case: case.dt_rule == "auto", "<<dt=auto>>"))
    allow_unstable: bool = parameter(False, "", "run a dt above the exact stability limit instead of "
                                     "refusing it", Flag())
    # Below 1/2 of dx a shifted particle stays inside its own lattice cell.
    jitter: float = parameter(0.0, "1", "random shift of interior particles, fraction of dx",
                              Number(0.0, 0.5, closed_below=True,
                                     why="a shifted particle stays in its own lattice cell"))
    # numpy's generator takes any whole number >= 0; netCDF stores the attribute as an int64.
    seed: int = parameter(0, "", "seed of the jitter",
                          Whole(0, 2**63, why="the jitter's seed; netCDF stores it as an int64"),
                          used_only_if=(lambda case: case.jitter > 0, "<<jitter>> > 0"))
    allow_large: bool = parameter(False, "", f"run a case over this machine's memory or over {MAX_STEPS:g} "
                                  "steps instead of refusing it", Flag(), in_name=False)

    def __post_init__(self):
        # Parameters whose check needs others go last (stable sort: field order otherwise).
        for name, declared in sorted(PARAMETERS.items(), key=lambda item: bool(item[1].check.needs)):
            object.__setattr__(self, name, declared.check.check(self, name, getattr(self, name)))
        SCENES[self.scene].check(self)
        self._check_unused_parameters()
        self._check_wall_smoothing()
        self._check_size()
        if self.dt_rule is None:
            for t in self.times:
                _check_step_multiple("t_end" if t == self.t_end else "times", t, self.dt)

    def _check_wall_smoothing(self):
        """The walls' smoothing length, like the interior's, must let the kernel reach a neighbour."""
        low = 1.0 / KERNELS[self.kernel].support_factor
        if not self.h_wall_ratio * self.h_over_dx > low:
            raise CaseError(
                f"<<h_wall_ratio>> = {self.h_wall_ratio!r}: the walls' h/dx = h_wall_ratio * h_over_dx = "
                f"{self.h_wall_ratio * self.h_over_dx:g} must exceed 1 / kernel support factor = {low:g} "
                f"(the kernel's support must exceed dx to reach any neighbour); with "
                f"{setting('h_over_dx', self.h_over_dx)} and {setting('kernel', self.kernel)} the allowed "
                f"range is ({low / self.h_over_dx:g}, {PARAMETERS['h_wall_ratio'].check.high:g}]")

    def uses(self, name):
        """(whether parameter ``name`` changes this case's result, when it does as message text):
        a method-specific (scene-specific) parameter for the methods (scenes) whose record lists it,
        another by its
        ``used_only_if``."""
        if name in _METHOD_PARAMETERS:
            used = name in METHODS[self.method].uses
        elif name in SCENE_PARAMETERS:
            used = name in SCENES[self.scene].uses
        else:
            used = PARAMETERS[name].used_only_if is None or PARAMETERS[name].used_only_if[0](self)
        return used, _condition(name)

    def _check_unused_parameters(self):
        """A parameter that changes nothing in this case must keep its default (or the value the
        method fixes): otherwise identical runs would have two names."""
        fixes = METHODS[self.method].fixes
        for name, declared in PARAMETERS.items():
            used, condition = self.uses(name)
            keep = fixes.get(name, declared.default)
            if not used and getattr(self, name) != keep:
                fix = (f"leave it at its default {canonical(keep)}" if keep == declared.default
                       else f"set {setting(name, keep)}")
                raise CaseError(f"<<{name}>> = {getattr(self, name)!r}: only used with {condition}; {fix}")

    def _check_size(self):
        """Refuse a case over this machine's memory or over MAX_STEPS steps (unless allow_large),
        or over STEP_COUNT_LIMIT steps, with the estimate: before any array is made."""
        steps, how = self.steps_estimate()
        if not steps < STEP_COUNT_LIMIT:
            raise CaseError(f"<<dt>> = {self.dt!r}: {how} {steps:.3g} steps to <<t_end>> = {self.t_end!r} s; "
                            f"at most {STEP_COUNT_LIMIT:.3g} can be counted exactly")
        if steps > MAX_STEPS and not self.allow_large:
            raise CaseError(f"<<dt>> = {self.dt!r}: {how} {steps:.3g} steps to <<t_end>> = {self.t_end!r} s, "
                            f"over {MAX_STEPS:.3g}; set {setting('allow_large', True)} to run it anyway")
        memory = physical_memory()
        need = self.memory_estimate()
        if need > memory and not self.allow_large:
            raise CaseError(
                f"<<n>> = {self.n}: needs about {need / 1e9:.3g} GB ({self.particles} particles x "
                f"{self.neighbours_estimate:.0f} neighbours, {len(self.times)} output times), more than "
                f"this machine's {memory / 1e9:.3g} GB; set {setting('allow_large', True)} to run it anyway")

    @property
    def particles(self):
        """Real particles (``Scene.particle_estimate``), ghosts excluded."""
        return SCENES[self.scene].particle_estimate(self)

    @property
    def neighbours_estimate(self):
        """Neighbours of an interior particle (``registry.Method.neighbours``)."""
        return METHODS[self.method].neighbours(self)

    def memory_estimate(self):
        """Bytes of the operator's assembly and the output fields."""
        pairs = self.particles * self.neighbours_estimate
        return pairs * BYTES_PER_PAIR + len(self.times) * self.particles * BYTES_PER_FIELD_VALUE

    def steps_estimate(self):
        """(steps to t_end, how they were counted): t_end / dt, or for a dt rule the step it takes
        on an operator of spectral radius 8 alpha / dx^2 (dt = auto: dt_fraction of the
        integrator's limit; accurate: down to Euler's limit)."""
        if self.dt_rule is None:
            return self.t_end / self.dt, "t_end / dt ="
        radius = SPECTRAL_RADIUS_DX2_OVER_ALPHA * self.alpha / self.dx**2
        if self.dt_rule == "auto":
            step = self.dt_fraction * INTEGRATORS[self.integrator].interval / radius
        else:
            step = INTEGRATORS["euler"].interval / radius
        return self.t_end / step, "about"

    @property
    def dt_rule(self):
        """The rule (a key of DT_RULES) that chooses dt when the case runs; None for a given dt."""
        return self.dt if isinstance(self.dt, str) else None

    @property
    def output_step_unit(self):
        """The largest step (s) of which every output time is a whole multiple."""
        return _common_divisor(self.times)

    def with_dt_from_limit(self, limit):
        """This case with dt = the largest step <= dt_fraction * limit (s) that divides every output
        time, so the outputs stay whole multiples of dt. It keeps the dt_fraction that chose dt
        (messages quote it), so it is not validated again: dt divides the outputs by construction."""
        if not math.isfinite(limit):
            raise CaseError(f"<<dt>> = 'auto': integrator {self.integrator} has no stability limit; give dt")
        unit = self.output_step_unit
        resolved = copy.copy(self)
        object.__setattr__(resolved, "dt", unit / math.ceil(unit / (self.dt_fraction * limit)))
        return resolved

    @property
    def dx(self):
        """Particle spacing (cm): the scene's width over n - 1."""
        return SCENES[self.scene].extent(self)[0] / (self.n - 1)

    @property
    def h(self):
        """Smoothing length (cm)."""
        return self.h_over_dx * self.dx

    @property
    def h_range(self):
        """(smallest, largest) smoothing length (cm) of the field (smoothing.py): h and the walls'
        h_wall_ratio h. The stability estimate takes the smallest, the neighbour estimate the largest."""
        return (self.h * min(1.0, self.h_wall_ratio), self.h * max(1.0, self.h_wall_ratio))

    @property
    def ny(self):
        """Rows of the output grid."""
        return SCENES[self.scene].ny(self)

    @property
    def out_steps(self):
        """Step numbers of the output times (dt must be a number)."""
        return np.array([int(round(t / self.dt)) for t in self.times], dtype=np.int64)

    def replace(self, **changes):
        """A new validated Case with some parameters changed."""
        return dataclasses.replace(self, **changes)

    def parameters(self):
        """The parameters as a plain dict (times as a tuple of floats)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    def changes(self):
        """The parameters that differ from their defaults ({name: value}, in field order); output
        times count as default when they are the paper's times up to t_end."""
        default = Case(scene=self.scene)
        changed = {}
        for name, value in self.parameters().items():
            usual = default_times(self.t_end) if name == "times" else getattr(default, name)
            if value != usual:
                changed[name] = value
        return changed

    def name(self):
        """Canonical file stem: the scene, n, the method unless it is the default one, the method's
        ``head`` parameters (SPH: h and ghost, the study axes), then every other parameter that
        differs from its default, changes the result and is ``in_name``, as ``<tag><value>``. One
        case, one name; adding a parameter with a default leaves the names of existing cases as
        they were."""
        head = METHODS[self.method].head
        parts = [self.scene, f"n{self.n}"]
        if self.method != PARAMETERS["method"].default:
            parts.append(self.method)
        parts += [_name_item(name, getattr(self, name)) for name in head]
        for name, value in self.changes().items():
            if name not in (*_NAME_HEAD, *head) and PARAMETERS[name].in_name and self.uses(name)[0]:
                parts.append(_name_item(name, value))
        return "_".join(parts)

    def cli_args(self):
        """The ``sphstudy run`` options that reproduce this case: those of the parameters that differ
        from their defaults, so a new parameter with a default leaves every existing command as it
        was (and Snakemake does not rerun the cases for it)."""
        args = []
        for name, value in self.changes().items():
            option = "--" + name.replace("_", "-")
            if isinstance(value, bool):
                args.append(option if value else "--no-" + name.replace("_", "-"))
            elif isinstance(value, tuple):
                args += [option, *map(canonical, value)]
            else:
                args += [option, canonical(value)]
        return args


PARAMETERS = {f.name: dataclasses.replace(f.metadata["parameter"], name=f.name, default=f.default)
              for f in dataclasses.fields(Case)}
# Units of the parameters that have one (netCDF `units` attributes).
UNITS = {name: declared.unit for name, declared in PARAMETERS.items() if declared.unit}
# Parameters that some method uses and another may not (``registry.Method.uses``).
_METHOD_PARAMETERS = {name for record in METHODS.values() for name in record.uses}
# What every file name starts with, in this order (see ``Case.name``).
_NAME_HEAD = ("scene", "n", "method")


def _name_item(name, value):
    """``<tag><value>`` of a file name; a text value after '-', so it never reads as a number."""
    separator = "-" if isinstance(value, str) else ""
    return f"{PARAMETERS[name].tag or name}{separator}{canonical(value)}"


def _condition(name):
    """When parameter ``name`` changes a result, as message text ('' always)."""
    if name in _METHOD_PARAMETERS:
        return " or ".join(setting("method", method) for method, record in METHODS.items()
                           if name in record.uses)
    if name in SCENE_PARAMETERS:
        return " or ".join(setting("scene", scene) for scene, record in SCENES.items()
                           if name in record.uses)
    return PARAMETERS[name].used_only_if[1] if PARAMETERS[name].used_only_if else ""


def parameter_table():
    """The parameters as a Markdown table, one row each: the README's, from the declarations."""
    rows = ["| parameter | default | unit | allowed | what |", "|---|---|---|---|---|"]
    for name, declared in PARAMETERS.items():
        allowed = declared.check.allowed()
        if _condition(name):
            allowed += f"; only with {str(CaseError(_condition(name)))}"
        rows.append(f"| `{name}` | {declared.shown_default} | {declared.unit} | {allowed} | {declared.help} |")
    return "\n".join(rows) + "\n"


def default_times(t_end):
    """Output times when none are given: the paper's 1, 4, 8 s before t_end, and t_end."""
    return tuple(t for t in PAPER_TIMES if t < t_end) + (float(t_end),)


def _is_number(value):
    """A real number, not text and not a boolean (YAML's true is Python's 1)."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _common_divisor(times):
    """Largest T (s) of which every time is a whole multiple (times read as decimals)."""
    common = Fraction(times[0]).limit_denominator(10**9)
    for t in times[1:]:
        f = Fraction(t).limit_denominator(10**9)
        common = Fraction(math.gcd(common.numerator * f.denominator, f.numerator * common.denominator),
                          common.denominator * f.denominator)
    return float(common)


def _check_step_multiple(name, t, dt):
    steps = t / dt
    if abs(steps - round(steps)) > STEP_TOLERANCE or round(steps) < 1:
        raise CaseError(
            f"<<{name}>>: {t!r} s is not a whole multiple of dt = {dt!r} s (within {STEP_TOLERANCE:g} dt)"
        )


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
    rest = [name for name in PARAMETERS if name not in (*given, *_NAME_HEAD) and PARAMETERS[name].in_name
            and (name not in _METHOD_PARAMETERS or name in record.uses)
            and (name not in SCENE_PARAMETERS or name in SCENES[scene].uses)]
    changes = _parse_changes(text, rest)
    if changes is None:
        raise CaseError(f"{stem!r} is not a case name: cannot read {text!r} as parameters")
    case = Case(**given, **changes, allow_large=allow_large)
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


if __name__ == "__main__":
    import sys

    if sys.argv[1:] != ["--markdown"]:
        sys.exit("usage: python -m sphstudy.case --markdown  (prints the README's parameter table)")
    print(parameter_table(), end="")
