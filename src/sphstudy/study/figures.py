"""The gathered figures, one registered ``Figure`` each: the grid axes it needs of the table, the
files it writes, and what its drawing reads besides the table (``sphstudy.study.drawing`` draws it).

A config's ``figures`` are checked against this registry when it is read (``configs.load_study``),
before any case runs; params/schema.yaml lists the same names (a test checks), and each figure's
report caption is ``report/<name>.rst``, or ``report/<scene>/<name>.rst`` where the study's scene
has its own (``caption``). This module imports nothing heavy: the Snakefile plans
with it, and matplotlib is loaded only when a figure is drawn.
"""
from dataclasses import dataclass
from pathlib import Path

from ..common.parameters import CaseError, canonical


@dataclass(frozen=True)
class Figure:
    """A gathered figure: its ``name``, the grid axes its table must have (``needs``), the
    files it writes (``files``; ``{t}``: one file per output time, in canonical form), whether
    it reads the case files (``reads_cases``), whether it draws the refined optimum
    (``refined``: the ``sphstudy optimise`` CSV, where the study has one) and the scenes it is
    drawn for (``moving``: only those whose material moves, True, or only fixed ones, False;
    None: any)."""

    name: str
    needs: tuple
    files: tuple
    reads_cases: bool = False
    refined: bool = False
    moving: bool = None


# The registry, in the order a config's default takes them (params/schema.yaml lists the same names).
FIGURES = {figure.name: figure for figure in (
    Figure("fig3_error_vs_h", ("h_over_dx",), ("fig3_error_vs_h.png",), refined=True),
    Figure("contours", ("h_over_dx", "ghost"), ("contours_t{t}.png",), reads_cases=True, moving=False),
    Figure("timing", ("h_over_dx", "ghost"), ("timing.csv", "timing.png"), moving=False),
    Figure("speed_vs_error", (), ("speed_vs_error.csv", "speed_vs_error.png")),
    Figure("stability_map", (), ("stability_map.png",)),
    Figure("lattice_factor", ("h_over_dx",), ("lattice_factor.png",), moving=False),
    Figure("error_vs_time", (), ("error_vs_time.png",)),
    Figure("error_vs_peclet", (), ("error_vs_peclet.csv", "error_vs_peclet.png"), moving=True),
    Figure("disorder_vs_time", (), ("disorder_vs_time.png",), moving=True),
    Figure("fields_at_t_end", (), ("fields_at_t_end.png",), reads_cases=True, moving=True),
)}
# What a config makes unless it says otherwise: the paper's figures (a grid over h_over_dx, ghost).
PAPER_FIGURES = tuple(FIGURES)[:4]


def caption(name, scenes, root="."):
    """The report caption (under ``root``, the workflow's folder) of figure or table ``name``, or of
    ``workflow`` (the report's introduction), for a study of ``scenes``: ``report/<scene>/<name>.rst``
    where the study has one scene and that scene has its own text, else ``report/<name>.rst``."""
    scenes = set(scenes)
    own = f"report/{next(iter(scenes))}/{name}.rst" if len(scenes) == 1 else None
    return own if own and Path(root, own).is_file() else f"report/{name}.rst"


def check_figures(names, grid_axes, what, moving=()):
    """Raise ConfigError for the first figure of ``names`` that is unknown, needs grid axes
    missing from ``grid_axes`` (those of ``what``: a study or a table), or is not drawn for a
    scene of it (``moving``: whether each of its scenes' material moves)."""
    for name in names:
        if name not in FIGURES:
            raise CaseError(f"figures: unknown figure {name!r}; choose from {', '.join(FIGURES)}")
        if FIGURES[name].moving is not None and any(m != FIGURES[name].moving for m in moving):
            kinds = {True: "moving material", False: "fixed geometry"}
            raise CaseError(f"figures: {name} is drawn for scenes of {kinds[FIGURES[name].moving]} "
                            f"only; {what} has scenes of {kinds[not FIGURES[name].moving]}")
        needs = FIGURES[name].needs
        missing = [axis for axis in needs if axis not in grid_axes]
        if missing:
            raise CaseError(f"figures: {name} needs a grid over {' and '.join(needs)}; "
                              f"{what} has a grid over {', '.join(grid_axes) or 'nothing'} "
                              f"(missing {', '.join(missing)})")


def figure_files(names, times):
    """The files each figure of ``names`` writes (in results/<name>/), by figure name, for a
    study with output ``times``."""
    return {name: [file.format(t=canonical(t)) for file in FIGURES[name].files
                   for t in (times if "{t}" in file else [None])] for name in names}


def jobs(files, count):
    """The figures of ``files`` ({figure name: its files}, as ``figure_files`` gives) shared out among
    at most ``count`` jobs of about equal drawing work (counted in images), heaviest first onto the
    least loaded job: {job name: [figure names]}, jobs named ``figures_<k>``. One job a figure where
    there are cores enough; fewer where a job's start-up costs more than drawing in parallel saves."""
    work = {name: sum(file.endswith(".png") for file in paths) for name, paths in files.items()}
    loads = [[0, []] for _ in range(max(1, min(count, len(work))))]
    for name in sorted(work, key=lambda n: -work[n]):
        lightest = min(loads, key=lambda load: load[0])
        lightest[0] += work[name]
        lightest[1].append(name)
    order = list(files)
    return {f"figures_{k}": sorted(group, key=order.index) for k, (_, group) in enumerate(loads) if group}
