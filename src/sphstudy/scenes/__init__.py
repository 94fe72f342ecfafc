"""Scenes: a benchmark's geometry, the kind of each wall, its initial data and its exact solution,
one module each (pyro2's ``problems/``), each saying in its docstring why it verifies the solver.

A scene says what the solver builds and nothing more: its particles (which are held at a wall
temperature), the ghosts its walls need (none where no wall needs them), the grid method's stencil,
the exact field the error is measured against, and where its walls are (``wall_distance``, for a
smoothing length that varies near them). A scene declares the Case parameters it reads beyond
the common ones (``Scene.parameters``; ``Case`` takes its fields from them: ``SCENE_PARAMETERS``),
naming another scene's declaration where both read one; the other scenes' must keep their
defaults. A new scene is one module here and one entry in ``SCENES``; nothing outside its module
names it.

A user's own scene lives in the user's own package and is found through the entry point group
``sphstudy.scenes`` (docs/own_scene.md), as pytest finds its plugins: every process that builds
this registry (``sphstudy run``, a study's jobs, the Snakefile) sees it.
"""
import re
from importlib.metadata import entry_points

from ..common.parameters import SceneEntryPointError
from .base import Scene
from .cellular import Cellular
from .convective_plate import ConvectivePlate
from .couette import Couette
from .disk import Disk
from .plate import Plate

# The entry point group of users' scenes ([project.entry-points."sphstudy.scenes"] in a pyproject.toml).
ENTRY_POINT_GROUP = "sphstudy.scenes"
# A scene's name starts case file names (<scene>_n<n>_...): lower-case letters, digits and '_'.
NAME = re.compile(r"[a-z][a-z0-9_]*")


def _origin(point):
    """The entry point and the distribution declaring it, as message text."""
    dist = f"{point.dist.name} {point.dist.version}" if point.dist is not None else "an unknown distribution"
    return f"scene entry point '{point.name} = {point.value}' (group {ENTRY_POINT_GROUP}) of {dist}"


def _one_line(error):
    """An exception as one line of text: its type and the first line of its message."""
    text = str(error).strip().splitlines()
    return f"{type(error).__name__}: {text[0]}" if text else type(error).__name__


def clash(scene, earlier):
    """The first parameter ``scene`` declares that one of the ``earlier`` scenes declares
    otherwise, as message text; None if there is none (one parameter, one declaration)."""
    for other in earlier:
        for name, declaration in scene.parameters.items():
            if name in other.parameters and other.parameters[name] != declaration:
                return (f"its parameter {name!r} is declared otherwise by the scene {other.name}: name "
                        f"that declaration ({type(other).__name__}.parameters[{name!r}]) or give the "
                        "parameter another name")
    return None


def declarations(scenes):
    """{name: declaration} of the parameters the ``scenes`` declare, in their order; raises
    ValueError if two declare one name differently (``clash``)."""
    declared = {}
    for k, scene in enumerate(scenes):
        problem = clash(scene, scenes[:k])
        if problem:
            raise ValueError(f"scene {scene.name}: {problem}")
        declared.update(scene.parameters)
    return declared


def entry_point_scene(point, scenes, scene_parameters):
    """The Scene that entry point ``point`` names (a Scene subclass, made with no arguments, or a
    Scene instance), checked against the ``scenes`` registered before it and the parameters they
    declare (``scene_parameters``); raises SceneEntryPointError saying what is wrong."""
    origin = _origin(point)
    try:
        loaded = point.load()
    except Exception as error:  # noqa: BLE001  (any failure of the user's module is reported alike)
        raise SceneEntryPointError(f"{origin}: cannot be imported: {_one_line(error)}") from error
    if isinstance(loaded, type) and issubclass(loaded, Scene):
        try:
            loaded = loaded()
        except Exception as error:  # noqa: BLE001
            raise SceneEntryPointError(f"{origin}: {loaded.__name__}() failed: {_one_line(error)}") from error
    if not isinstance(loaded, Scene):
        raise SceneEntryPointError(f"{origin}: names {loaded!r}, not a sphstudy.scenes.base.Scene "
                                   "(a subclass of it, or an instance)")
    if loaded.name != point.name:
        raise SceneEntryPointError(f"{origin}: the scene's name is {loaded.name!r}; the entry point's "
                                   "name must be the scene's name")
    if loaded.name in scenes:
        taken = type(scenes[loaded.name])
        raise SceneEntryPointError(f"{origin}: the name {loaded.name!r} is taken by the scene "
                                   f"{taken.__module__}.{taken.__name__}; give the scene another name")
    if not NAME.fullmatch(loaded.name):
        raise SceneEntryPointError(f"{origin}: the name {loaded.name!r} must be lower-case letters, "
                                   "digits and '_', starting with a letter (it starts case file names)")
    problem = clash(loaded, scenes.values())
    if problem:
        raise SceneEntryPointError(f"{origin}: {problem}")
    foreign = [name for name in loaded.uses if name not in {**scene_parameters, **loaded.parameters}]
    if foreign:
        raise SceneEntryPointError(
            f"{origin}: its uses lists {', '.join(map(repr, foreign))}, not a scene parameter "
            f"({', '.join(scene_parameters)}): declare a parameter of its own in the scene's "
            "parameters (sphstudy.common.parameters.declare), or name another scene's declaration")
    return loaded


def with_entry_points(scenes, points):
    """``scenes`` followed by the scenes the entry points ``points`` name, each checked
    (``entry_point_scene``) against the built-in scenes and those found before it."""
    found = dict(scenes)
    for point in points:
        found[point.name] = entry_point_scene(point, found, declarations(list(found.values())))
    return found


# The first is the default scene; the users' scenes (entry points) follow the built-in ones.
SCENES = with_entry_points({scene.name: scene for scene in (Plate(), ConvectivePlate(), Disk(), Couette(),
                                                             Cellular())},
                           entry_points(group=ENTRY_POINT_GROUP))
# Parameters some scene reads and another may not ({name: declaration}, ``Scene.parameters``):
# Case's fields beside the common ones.
SCENE_PARAMETERS = declarations(list(SCENES.values()))
