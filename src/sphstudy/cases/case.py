"""``Case``: the validated, immutable description of one run, and its canonical name.

Each parameter is declared once (``parameters.parameter``: unit, help, check, when it is used, how
file names show it): a common one on its Case field here, a scene's in its scene's module
(``Scene.parameters``), from which Case takes its fields (``_with_scene_parameters``); validation, the ``sphstudy run`` options, file names
(``names``) and docs/parameters.md (``parameter_table``) derive from that. Every parameter is
checked when a Case is made; a bad one raises ``CaseError`` naming the parameter, the value and
what is allowed. Units: cm, s, degree_Celsius, cm2 s-1.
"""
import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from . import cost
from ..motion.grid_schemes import ADVECTION
from ..sph.consistent import fits_on_lattice
from ..stepping.integrators import INTEGRATORS, implicit_integrators
from ..files.netcdf import TEMP_SUFFIX_BYTES
from ..sph.kernels import KERNELS
from ..sph.laplacians import LAPLACIANS
from ..methods.spatial import METHODS
from ..common.parameters import (TINY_TEMPERATURE, TINY_WHY, UNSET, CaseError, Choice, Flag, Number,
                                 NumberOrRule, Times, Whole, canonical, parameter, setting)
from ..scenes import SCENE_PARAMETERS, SCENES
from ..stepping.timestep import DT_RULES, check_step_multiple, common_divisor

# Particle shifting between steps (remedies.py): none, or Fickian (Lind, Xu, Stansby & Stansby 2012).
SHIFTING = {"none": "no shifting", "fickian": "Fickian shifting with the Taylor correction"}
# The longest case name (bytes): a file name holds 255 (Linux's NAME_MAX), less '.nc' and the
# temporary suffix of an atomic write (io.TEMP_SUFFIX_BYTES), the same on every machine.
MAX_NAME_BYTES = 255 - len(".nc") - TEMP_SUFFIX_BYTES

def _with_scene_parameters(cls):
    """``cls`` made the frozen dataclass whose fields are its own (the common parameters) and the
    scenes' (``SCENE_PARAMETERS``), each of those after the common one it ``follows`` (after them
    all if none), in the scenes' order: the field order, in which file names list parameters.
    A scene's parameter that is a common one, or follows none, stops the import with one line."""
    common = dict(cls.__annotations__)
    annotations = {}
    for name, declared in SCENE_PARAMETERS.items():
        scene = next(scene for scene in SCENES.values() if name in scene.parameters)
        if name in common:
            raise TypeError(f"scene {scene.name} ({type(scene).__module__}.{type(scene).__name__}) "
                            f"declares the parameter {name!r}, which every scene has; give its own "
                            "another name")
        if declared.follows is not None and declared.follows not in common:
            raise TypeError(f"scene {scene.name}: its parameter {name!r} follows {declared.follows!r}, "
                            f"not a common parameter ({', '.join(common)})")
    for follows in (*common, None):
        if follows is not None:
            annotations[follows] = common[follows]
        for name, declared in SCENE_PARAMETERS.items():
            if declared.follows == follows:
                annotations[name] = type(declared.default)
                setattr(cls, name, dataclasses.field(default=UNSET, metadata={"parameter": declared}))
    cls.__annotations__ = annotations
    return dataclass(frozen=True)(cls)


@_with_scene_parameters
class Case:
    """One run of the study. Defaults: the paper's optimum, 41 x 41 particles, Euler, dt = 1 ms.

    Each field declares its parameter (``parameter``; the scenes' in their modules): validation,
    the command line's options and help, file names and docs/parameters.md (``parameter_table``)
    all come from these declarations.
    """

    scene: str = parameter(next(iter(SCENES)), "", "benchmark scene", Choice(SCENES))
    method: str = parameter("sph", "", "spatial method (fd: five-point finite differences with each wall's rule)",
                            Choice(METHODS))
    n: int = parameter(41, "", "particles across the scene: its width along x (the Couette channel: "
                       "wall to wall), dx = that / (n - 1)",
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
    times: tuple[float, ...] | None = parameter(None, "s", "output times (t_end is always one)",
                                                Times(), default_text="the scene's up to t_end: 1 4 8 s on the plates")
    # The scenes' lengths follow here (``Scene.parameters``, follows="times").
    # Diffusivities 1e-8 to 1e8 cm2 s-1 (gases, liquids and solids lie within 1e-4 .. 10), with the
    # scenes' lengths 10 nm to 10 km: inside them dx^2, alpha / dx^2 and the kernel's 1 / h^3 stay
    # far from floating-point underflow and overflow at any n memory allows.
    alpha: float = parameter(1.0, "cm2 s-1", "thermal diffusivity",
                             Number(1e-8, 1e8, closed_below=True, closed_above=True))
    # |Ti| and |Tb| up to 1e100, so that Ti - Tb and the error's squares stay finite; a nonzero one
    # from 1e-100 on, so that they stay normal floats (1e-200 > 2.2e-308), not subnormal ones whose
    # digits underflow away (``TINY_TEMPERATURE``).
    Ti: float = parameter(100.0, "degree_Celsius", "initial temperature",
                          Number(-1e100, 1e100, closed_below=True, closed_above=True,
                                 nonzero="errors are in percent of Ti", smallest=TINY_TEMPERATURE,
                                 why_smallest=TINY_WHY))
    # The scenes' temperatures, walls' data and flows follow here (follows="Ti").
    advection: str = parameter(
        "muscl", "", "grid scheme for moving material: muscl (MC limiter), weno5 (WENO5-JS), comoving "
        "(the grid sheared with the flow)", Choice(ADVECTION),
        used_only_if=(lambda case: case.method == "fd" and SCENES[case.scene].moving,
                      "<<method=fd>> on a moving scene"))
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
    allow_large: bool = parameter(False, "", f"run a case over this machine's memory or over {cost.MAX_STEPS:g} "
                                  "steps instead of refusing it", Flag(), in_name=False)
    # The cellular flow's speed follows here (follows="allow_large").
    # The remedies of particles a flow disorders (SPH on a scene whose motion disorders them).
    remesh_every: int = parameter(
        0, "", "SPH on a disordering flow: remesh the particles onto the lattice every this many steps "
        "(0: never)", Whole(0, why="steps between remeshings, 0 for none"),
        used_only_if=(lambda case: case.method == "sph" and SCENES[case.scene].disorders,
                      "<<method=sph>> on a scene whose flow disorders the particles"), tag="remesh")
    shifting: str = parameter(
        "none", "", "SPH on a disordering flow: particle shifting after every step (fickian: Lind et al. "
        "2012, with the Taylor correction of T)", Choice(SHIFTING),
        used_only_if=(lambda case: case.method == "sph" and SCENES[case.scene].disorders,
                      "<<method=sph>> on a scene whose flow disorders the particles"), tag="shift")

    def __post_init__(self):
        self._resolve_defaults()
        # Parameters whose check needs others go last (stable sort: field order otherwise).
        for name, declared in sorted(PARAMETERS.items(), key=lambda item: bool(item[1].check.needs)):
            object.__setattr__(self, name, declared.check.check(self, declared, getattr(self, name)))
        self._check_method_solves_scene()
        SCENES[self.scene].check(self)
        self._check_unused_parameters()
        self._check_dt_rule()
        self._check_times_summable()
        self._check_wall_smoothing()
        self._check_something_conducts()
        self._check_consistent_reach()
        cost.check_steps(self)
        if self.dt_rule is None:
            for t in self.times:
                check_step_multiple("t_end" if t == self.t_end else "times", t, self.dt)
        self._check_name_length()

    def _resolve_defaults(self):
        """Every parameter not given takes ``default``: the scene and the method first (checked
        then, as the other defaults follow them), then the grid scheme, then the rest."""
        for name in ("scene", "method"):
            declared = PARAMETERS[name]
            if getattr(self, name) is UNSET:
                object.__setattr__(self, name, declared.default)
            declared.check.check(self, declared, getattr(self, name))
        for name in ("advection", *PARAMETERS):
            if getattr(self, name) is UNSET:
                object.__setattr__(self, name, self.default(name))

    def default(self, name):
        """The value parameter ``name`` takes when it is not given: the one the method fixes (fd
        has no ghosts), else the scene's own (``Scene.defaults``, which may follow the method and
        scheme), else the declared one."""
        fixes = METHODS[self.method].fixes
        if name in fixes:
            return fixes[name]
        return SCENES[self.scene].defaults(self).get(name, PARAMETERS[name].default)

    def named_default(self, name):
        """The value of parameter ``name`` that the case's name leaves out: the one the method
        fixes, else the declared one, not the scene's (so a scene's defaults may change without
        renaming its cases); for the output times, the default scene's up to t_end."""
        fixes = METHODS[self.method].fixes
        if name in fixes:
            return fixes[name]
        if name == "times":
            return SCENES[PARAMETERS["scene"].default].output_times(self.t_end)
        return PARAMETERS[name].default

    def _check_method_solves_scene(self):
        """The scene must list the method (the spectral method needs a periodic box)."""
        methods = SCENES[self.scene].methods
        if self.method not in methods:
            raise CaseError(f"<<method>> = {self.method!r}: scene {self.scene} is solved by "
                            f"{', '.join(methods)}")

    def _check_dt_rule(self):
        """dt = accurate searches the implicit integrators' steps on a fixed scene, and the
        Runge-Kutta steps on a moving one (by step doubling); a fixed scene's explicit step is
        bounded by stability."""
        implicit = implicit_integrators()
        if self.dt == "accurate" and self.integrator not in implicit and not SCENES[self.scene].moving:
            raise CaseError(f"<<dt>> = 'accurate' with integrator {self.integrator}: on a fixed scene only "
                            f"for the implicit integrators ({', '.join(implicit)}); an explicit step is "
                            f"bounded by stability, use {setting('dt', 'auto')}")
        if self.dt == "accurate" and (self.remesh_every or self.shifting != "none"):
            raise CaseError(f"<<dt>> = 'accurate' with a remeshing or a shift: step doubling would "
                            "change how often they act, not only the step; use "
                            f"{setting('dt', 'auto')} with them")

    def _check_times_summable(self):
        """The scene's exact solution must be summable at the first output time."""
        shortest = SCENES[self.scene].shortest_time(self)
        if self.times[0] < shortest:
            raise CaseError(f"<<{'t_end' if self.times[0] == self.t_end else 'times'}>>: {self.times[0]!r} s "
                            "is shorter than the exact solution's series can be summed for with the size "
                            f"and alpha of this case (t >= {shortest:.3g} s)")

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

    def _check_something_conducts(self):
        """Ti equal to the scene's wall temperature (``held_temperature``: Tb, or T_inf on the
        convective plate) is no case: nothing conducts, the exact solution is Ti everywhere and the
        band of the maximum principle has no width."""
        held = SCENES[self.scene].held_temperature(self)
        if self.Ti == held:
            wall = next(name for name in ("Tb", "T_inf") if name in SCENES[self.scene].uses)
            raise CaseError(f"<<Ti>> = {self.Ti!r} equals <<{wall}>> = {held!r}: with the initial and "
                            "wall temperatures equal nothing conducts (the exact solution is Ti "
                            "everywhere); make them differ")

    def _check_consistent_reach(self):
        """The consistent Laplacian fits five derivatives: on the lattice the kernel must reach the
        diagonal neighbours at sqrt(2) dx, so h/dx > sqrt(2) / support factor (consistent.py: 1/sqrt(2)
        for the cubic spline and Wendland C2), and a little more, for their weight to condition
        the fit (``consistent.fits_on_lattice``, the run's own test on an interior particle).
        Jittered particles and a smaller h at the walls are still checked when the case runs."""
        if self.method != "sph" or self.laplacian != "consistent":
            return
        kernel = KERNELS[self.kernel]
        low = math.sqrt(2.0) / kernel.support_factor
        start = (f"<<h_over_dx>> = {self.h_over_dx!r} with <<laplacian=consistent>> and "
                 f"{setting('kernel', self.kernel)} must exceed sqrt(2) / {kernel.support_factor:g} = "
                 f"{low:.4g}")
        if not self.h_over_dx > low:
            raise CaseError(f"{start}: below it the kernel does not reach the diagonal neighbours "
                            "and the fit's moment matrix is singular")
        if not fits_on_lattice(kernel, self.h_over_dx):
            raise CaseError(f"{start} by enough for the diagonal neighbours' weight to condition the "
                            "fit's moment matrix; take a larger h_over_dx")

    def _check_name_length(self):
        """A case name longer than MAX_NAME_BYTES cannot be a file name: refused, naming the
        parameters that make it long. (A hash of the long part would shorten it, but then a name no
        longer says its case: ``names.case_from_name``, which batches and Snakemake rely on, could not
        read it back.)"""
        size = len(self.name().encode())
        if size > MAX_NAME_BYTES:
            items = sorted(((len(name_item(name, value).encode()), name)
                            for name, value in self._differing(self.named_default).items()
                            if PARAMETERS[name].in_name),
                           reverse=True)[:3]
            longest = ", ".join(f"<<{name}>> ({length} bytes)" for length, name in items)
            raise CaseError(f"the case name has {size} bytes, over the {MAX_NAME_BYTES} a case file's "
                            f"name can hold; its longest parts: {longest}: give them fewer digits or "
                            "values")

    def uses(self, name):
        """(whether parameter ``name`` changes this case's result, when it does as message text):
        a method-specific (scene-specific) parameter for the methods (scenes) whose record lists it,
        another by its ``used_only_if``."""
        if name in METHOD_PARAMETERS:
            used = name in METHODS[self.method].uses
        elif name in SCENE_PARAMETERS:
            used = name in SCENES[self.scene].uses
        else:
            used = PARAMETERS[name].used_only_if is None or PARAMETERS[name].used_only_if[0](self)
        return used, condition(name)

    def _check_unused_parameters(self):
        """A parameter that changes nothing in this case must keep its default (or the value the
        method fixes): otherwise identical runs would have two names."""
        fixes = METHODS[self.method].fixes
        for name in PARAMETERS:
            used, condition = self.uses(name)
            keep = self.default(name)
            if not used and getattr(self, name) != keep:
                fix = (f"set {setting(name, keep)}" if name in fixes
                       else f"leave it at its default {canonical(keep)}")
                raise CaseError(f"<<{name}>> = {getattr(self, name)!r}: only used with {condition}; {fix}")

    @property
    def dt_rule(self):
        """The rule (a key of DT_RULES) that chooses dt when the case runs; None for a given dt."""
        return self.dt if isinstance(self.dt, str) else None

    @property
    def output_step_unit(self):
        """The largest step (s) of which every output time is a whole multiple."""
        return common_divisor(self.times)

    @property
    def dx(self):
        """Particle spacing (cm): the scene's (``Scene.spacing``; its width over n - 1 by default)."""
        return SCENES[self.scene].spacing(self)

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

    def default_times(self):
        """The output times when none are given: the scene's (``Scene.output_times``) up to t_end."""
        return SCENES[self.scene].output_times(self.t_end)

    def changes(self):
        """The parameters that differ from their defaults for this scene and method (``default``;
        {name: value}, in field order); output times count as default when they are the scene's
        times up to t_end. The options of ``sphstudy run`` that make this case (``names.cli_args``)."""
        return self._differing(lambda name: self.default_times() if name == "times" else self.default(name))

    def _differing(self, usual):
        """{name: value} of the parameters whose value is not ``usual(name)``, in field order."""
        return {name: value for name, value in self.parameters().items() if value != usual(name)}

    def name(self):
        """Canonical file stem: the scene, n, the method unless it is the default one, the method's
        ``head`` parameters (SPH: h and ghost, the study axes), then every other parameter that
        differs from its declared default (``named_default``: not the scene's), changes the result
        and is ``in_name``, as ``<tag><value>``, in field order. One case, one name; adding a
        parameter with a default, or changing a scene's defaults, leaves the names of existing
        cases as they were."""
        head = METHODS[self.method].head
        parts = [self.scene, f"n{self.n}"]
        if self.method != PARAMETERS["method"].default:
            parts.append(self.method)
        parts += [name_item(name, getattr(self, name)) for name in head]
        for name, value in self._differing(self.named_default).items():
            if name not in (*NAME_HEAD, *head) and PARAMETERS[name].in_name and self.uses(name)[0]:
                parts.append(name_item(name, value))
        return "_".join(parts)


PARAMETERS = {f.name: dataclasses.replace(f.metadata["parameter"], name=f.name)
              for f in dataclasses.fields(Case)}
# Units of the parameters that have one (netCDF `units` attributes).
UNITS = {name: declared.unit for name, declared in PARAMETERS.items() if declared.unit}
# Parameters that some method uses and another may not (``operator.Method.uses``).
METHOD_PARAMETERS = {name for record in METHODS.values() for name in record.uses}
# What every file name starts with, in this order (see ``Case.name``).
NAME_HEAD = ("scene", "n", "method")


def name_item(name, value):
    """``<tag><value>`` of a file name; a text value after '-', so it never reads as a number."""
    separator = "-" if isinstance(value, str) else ""
    return f"{PARAMETERS[name].tag or name}{separator}{canonical(value)}"


def condition(name):
    """When parameter ``name`` changes a result, as message text ('' always)."""
    if name in METHOD_PARAMETERS:
        return " or ".join(setting("method", method) for method, record in METHODS.items()
                           if name in record.uses)
    if name in SCENE_PARAMETERS:
        return " or ".join(setting("scene", scene) for scene, record in SCENES.items()
                           if name in record.uses)
    return PARAMETERS[name].used_only_if[1] if PARAMETERS[name].used_only_if else ""


