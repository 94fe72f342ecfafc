"""The study's figures from its table (matplotlib, Agg backend): for each figure registered in
sphstudy.study.figures, the function of its name draws its files, ``(table, paths, cases_dir)``, from a
table of ``table.build_table`` (and the case files, for the contours); the frames behind the
timing, speed and Peclet figures, and their CSVs, come from ``analysis``.

A figure whose data the study lacks (every case refused or unstable, no case at the settings it
compares) raises ``NothingToDraw`` after writing its CSV; ``make_figures`` then writes in each of
its images what it could not draw and why, and says so in its log, so that a study of one case, or
of only failed cases, still finishes with its table and the figures it can draw.
"""
import itertools
import math
import sys
import textwrap
from pathlib import Path

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from . import lattice_factor as factor  # noqa: E402
from ..cases.case import Case  # noqa: E402
from ..cases.names import case_from_name  # noqa: E402
from ..scenes import SCENES  # noqa: E402
from .analysis import (CONVENTIONAL_H_OVER_DX, MEASURED, QUOTED_N, absent, moving_frame,  # noqa: E402
                       moving_speed_frame, peclet_frame, speed_frame, timing_frame, write_csv)
from .figures import FIGURES, check_figures, figure_files  # noqa: E402
from .table import (ACCURATE_BELOW, HAS_OUTPUT, OUTCOME_COLUMNS, OVERSHOOT_ABOVE, case_axes,  # noqa: E402
                    final_rows, grid_axes, outcome, read_named_case, without_unused)

# The paper's optimum and resolution (41 x 41 particles), shown for reference.
PAPER_H_OPT = 1.28
PAPER_N = 41
CASE_SECONDS_LABEL = "whole case (build, eigenvalues, stepping, exact solution)"
ISOTHERMS = np.arange(10.0, 100.0, 10.0)  # degree_Celsius
# Fig. 3's error axis is linear within at most this many percent, logarithmic beyond: the narrow
# kernels' errors (9 % at h/dx = 0.8) would otherwise flatten the curves near the optimum. Within
# that cap the linear range is the data's (``_linear_range``): the largest |error| within
# NEAR_OPTIMUM in h/dx of each line's grid optimum, rounded up to 1, 2 or 5 times a power of ten.
SYMLOG_LINEAR = 1.0
NEAR_OPTIMUM = 0.1
DPI = 130
# Characters of a 10 pt title that fit in an inch of figure width: titles wrap to the figure.
TITLE_CHARACTERS_PER_INCH = 14
# speed_vs_error labels at most this many points (of the Pareto front) by their h/dx.
MAX_LABELS = 30
# Fig. 3's zero crossings refined by root finding: stars with a black edge, apart from the data's dots.
REFINED_STYLE = {"marker": "*", "ms": 11, "mec": "k", "mew": 0.7, "zorder": 5}
# Marker and colour of each outcome (table.outcome) in the stability map.
OUTCOME_STYLE = {"accurate": ("o", "C2"), "stable": ("s", "C0"), "overshoot": ("^", "C1"),
                 "unstable": ("X", "C3"), "refused": ("v", "k")}


class NothingToDraw(Exception):
    """A figure the table holds no data for; the message says what is missing."""


def make_figures(table, names, cases_dir, folder, refined=None, log=sys.stdout):
    """Write the figures ``names`` (registered in sphstudy.study.figures) of ``table`` into ``folder``;
    their paths. ``refined``: the study's refined optimum (CSV of ``sphstudy optimise``), if any.
    A figure whose grid axes the table lacks is refused before any is drawn; one the table has no
    data for (``NothingToDraw``) is an image saying so, with a line to ``log``."""
    check_figures(names, grid_axes(table), "this table", {_scene(table).moving})
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for name, files in figure_files(names, table.time.values).items():
        paths = [folder / file for file in files]
        try:
            draw(FIGURES[name], table, paths, cases_dir, refined)
        except NothingToDraw as missing:
            plt.close("all")
            for path in paths:
                if path.suffix == ".png":
                    _not_drawn(name, str(missing), path)
            print(f"{name}: not drawn: {missing}", file=log, flush=True)
        written += paths
    return written


def _not_drawn(name, why, path):
    """An image at ``path`` that says figure ``name`` was not drawn, and ``why``."""
    fig = plt.figure(figsize=(6.0, 2.0))
    fig.text(0.5, 0.5, "\n".join([f"{name}: not drawn", *textwrap.wrap(why, 70)]), ha="center",
             va="center", fontsize=10)
    _save(fig, path)


def _completed(table):
    """Whether any case of ``table`` completed (has errors to draw)."""
    return bool((table.status == "completed").any())


NO_CASE_COMPLETED = "no case of the study completed (each was refused or unstable): no error to draw"


def _lines(table):
    """Every combination of the grid's axes other than h_over_dx and ghost, as {axis: value}."""
    axes = [d for d in table.case.dims if d not in ("h_over_dx", "ghost")]
    return [dict(zip(axes, values)) for values in itertools.product(*(table[a].values for a in axes))]


def _label(where):
    """``where`` ({setting: value}) as ``name = value`` items, a setting absent from a case (NaN or
    '': one it does not use, ``table.without_unused``) left out, as its case name leaves it out."""
    return ", ".join(f"{k} = {v:g}" if isinstance(v, (float, np.floating)) else f"{k} = {v}"
                     for k, v in where.items() if not absent(v))


def _log_scale(ax, which):
    """Axis ``which`` ("x" or "y") of ``ax`` logarithmic, with minor ticks (and their grid lines)
    at 2 and 5 times each power of ten only: matplotlib's eight a decade cost a fifth of a log
    figure's drawing time, mostly in the layout's tick bookkeeping."""
    getattr(ax, f"set_{which}scale")("log")
    getattr(ax, f"{which}axis").set_minor_locator(matplotlib.ticker.LogLocator(subs=(2.0, 5.0)))


def _save(fig, path):
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def fig3_error_vs_h(table, paths, refined=None):
    """The paper's Fig. 3: centre error at the final time against h/dx, one panel per ghost setting
    (one panel if ghost is not swept) on one error axis, one line per resolution (and per value of
    any other axis), the grid optimum ringed, the zero crossings as open diamonds on zero (with
    ``refined``, the CSV of ``sphstudy optimise``: its crossings as filled dots inside them), the
    paper's h_opt = 1.28 dashed; the legend below the panels."""
    if not _completed(table):
        raise NothingToDraw(NO_CASE_COMPLETED)
    t = float(table.time[-1])
    crossings_found = _refined_crossings(refined)
    scenes = table.scene.values if "scene" in table.dims else [table.attrs.get("scene", Case().scene)]
    # The paper's h_opt = 1.28 is drawn on Fig. 3 of the scene it solved only (``Scene.paper``).
    paper_scene = any(SCENES[str(scene)].paper for scene in np.ravel(scenes) if str(scene) in SCENES)
    ghosts = list(table.ghost.values) if "ghost" in table.dims else [bool(table.attrs["ghost"])]
    fig, axes = plt.subplots(1, len(ghosts), figsize=(5.2 * len(ghosts) + 1, 5.4), sharex=True,
                             sharey=True, squeeze=False, layout="constrained")
    for ax, ghost in zip(axes[0], ghosts):
        for k, where in enumerate(_lines(table)):
            point = {**where, "ghost": ghost} if "ghost" in table.dims else where
            curve = table.centre_error.sel(**point).isel(time=-1)
            if curve.isnull().all():
                continue  # only failed cases on this line
            colour = f"C{k}"
            ax.plot(table.h_over_dx, curve, "o-", ms=3, lw=1.2, color=colour,
                    label=_label(where) or f"n = {table.attrs.get('n', '')}")
            # Open markers, smaller for each further line, so that coinciding ones nest, not hide.
            size = max(4.0, 12.0 - 3.0 * k)
            ax.plot(table.h_opt_grid.sel(**point), table.centre_error_at_h_opt.sel(**point), "o",
                    ms=size, mfc="none", mec=colour, mew=1.4)
            crossings = table.h_zero_crossing.sel(**point).dropna("crossing")
            ax.plot(crossings, np.zeros(crossings.size), "D", ms=size * 0.8, mfc="none", mec=colour,
                    mew=1.4)
            if crossings_found is not None:
                mine = crossings_found
                for axis, value in point.items():
                    mine = mine[mine[axis] == value] if axis in mine else mine
                ax.plot(mine.h_over_dx, np.zeros(len(mine)), ls="none", **REFINED_STYLE, color=colour)
        ax.axhline(0.0, color="0.5", lw=0.8)
        if paper_scene:
            ax.axvline(PAPER_H_OPT, color="k", ls="--", lw=1)
        ax.set_xlabel("smoothing length h / dx")
        ax.set_title("with ghost particles" if ghost else "without ghost particles")
        ax.grid(alpha=0.3)
    ax = axes[0][0]
    linear = _linear_range(table)
    ax.set_yscale("symlog", linthresh=linear)
    final = table.centre_error.isel(time=-1)
    low = 1.15 * min(float(final.min()), -linear)  # NaN (failed cases) skipped
    high = 1.15 * max(float(final.max()), linear)
    ticks = [v for v in _symlog_ticks(linear) if low <= v <= high]
    ax.set_yticks(ticks, [f"{v:g}" for v in ticks])
    ax.set_ylim(low, high)
    ax.set_ylabel(f"centre error at t = {t:g} s, (T_exact - T_SPH) / Ti [%]\n"
                  f"(linear within +-{linear:g} %, logarithmic beyond)")
    handles, labels = ax.get_legend_handles_labels()
    if paper_scene:
        handles.append(plt.Line2D([], [], color="k", ls="--", lw=1))
        labels.append(f"paper's optimum h/dx = {PAPER_H_OPT} (its scene)")
    handles += [plt.Line2D([], [], ls="none", marker="o", ms=8, mfc="none", mec="0.3", mew=1.4),
                plt.Line2D([], [], ls="none", marker="D", ms=6, mfc="none", mec="0.3", mew=1.4)]
    labels += ["grid optimum (smallest |error|)", "zero crossing (interpolated)"]
    if crossings_found is not None:
        handles.append(plt.Line2D([], [], ls="none", **REFINED_STYLE, color="0.3"))
        within = f", to {crossings_found.xtol.max():g} in h/dx" if "xtol" in crossings_found else ""
        labels.append(f"zero crossing (root finding on real runs{within})")
    fig.legend(handles, labels, loc="outside lower center", ncols=3, fontsize=8)
    units = {"dt": " s"}
    fixed = [f"{name} = {table.attrs[name]}{units.get(name, '') if not isinstance(table.attrs[name], str) else ''}"
             for name in ("scene", "kernel", "laplacian", "integrator", "dt") if name in table.attrs]
    fig.suptitle("\n".join(textwrap.wrap(f"Centre error against smoothing length ({', '.join(fixed)})", 90)),
                 fontsize=10)
    _save(fig, paths[0])


def _linear_range(table):
    """Fig. 3's symlog linear range (percent): the largest |centre error| at the final time within
    NEAR_OPTIMUM in h/dx of its line's grid optimum, rounded up to 1, 2 or 5 times a power of ten,
    capped at SYMLOG_LINEAR (which a table without finite errors near an optimum gets)."""
    final = table.centre_error.isel(time=-1)
    near = np.abs(table.h_over_dx - table.h_opt_grid) <= NEAR_OPTIMUM + 1e-9
    largest = float(np.abs(final.where(near)).max())  # NaN skipped; NaN if nothing is left
    if not largest > 0.0:
        return SYMLOG_LINEAR
    power = 10.0 ** math.floor(math.log10(largest))
    nice = next(step * power for step in (1.0, 2.0, 5.0, 10.0) if step * power >= largest * (1 - 1e-9))
    return min(float(f"{nice:.3g}"), SYMLOG_LINEAR)


def _symlog_ticks(linear):
    """Ticks of a symlog axis linear within +-``linear``: 0, half of it and it, then doubling."""
    return [0.0] + [sign * float(f"{linear * 2.0 ** k:.3g}") for k in range(-1, 12) for sign in (-1, 1)]


def _refined_crossings(path):
    """The zero crossings of ``sphstudy optimise``'s CSV at ``path`` (a DataFrame), None without one."""
    if path is None:
        return None
    frame = pd.read_csv(path)
    return frame[frame.kind == "zero crossing"]


def lattice_factor(table, paths):
    """Why the optimum sits where it does: the centre error at the final time against h/dx, with
    ghosts (one line per resolution), beside the error the lattice factor alone causes, the exact
    plate at diffusivity S(h/dx) alpha against the exact plate (``sphstudy.study.lattice_factor``), and S - 1 on
    a second axis; the lattice factor's zero crossings as dotted lines."""
    t = float(table.time[-1])
    with_ghosts = table.sel(ghost=True) if "ghost" in table.dims else table
    template = case_from_name(str(np.ravel(with_ghosts.case.values)[0]))
    h = np.linspace(float(table.h_over_dx.min()), float(table.h_over_dx.max()), 241)
    S = np.array([factor.lattice_factor(value, template.kernel) for value in h])
    caused = [factor.lattice_factor_error(template.replace(h_over_dx=value), t) for value in h]
    fig, ax = plt.subplots(figsize=(8.5, 5.0), layout="constrained")
    for k, where in enumerate(_lines(table)):
        curve = with_ghosts.centre_error.sel(**where).isel(time=-1)
        ax.plot(table.h_over_dx, curve, "o-", ms=3, lw=1.2, color=f"C{k}",
                label=f"study, {_label(where) or 'with ghosts'}")
    ax.plot(h, caused, "k--", lw=1.4, label="caused by the lattice factor alone: "
            "(T(alpha) - T(S alpha)) / Ti")
    for crossing in h[:-1][np.diff(np.sign(S - 1.0)) != 0]:
        ax.axvline(crossing, color="0.4", ls=":", lw=1)
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_yscale("symlog", linthresh=SYMLOG_LINEAR)
    low, high = ax.get_ylim()
    ticks = [v for v in _symlog_ticks(SYMLOG_LINEAR) if low <= v <= high]
    ax.set_yticks(ticks, [f"{v:g}" for v in ticks])
    ax.set_ylim(low, high)  # fixed: the right axis' zero is aligned to it
    ax.set_xlabel("smoothing length h / dx")
    ax.set_ylabel(f"centre error at t = {t:g} s [% of Ti]\n(linear within +-{SYMLOG_LINEAR:g} %)")
    ax.grid(alpha=0.3)
    second = ax.twinx()
    second.plot(h, S - 1.0, color="C3", lw=1, alpha=0.7)
    second.set_yscale("symlog", linthresh=1e-3)
    second.set_ylabel("S(h/dx) - 1 (red; dotted lines: S = 1)", color="C3")
    _align_zeros(ax, second)
    ax.set_title(f"The optimum is where the lattice factor is 1 ({template.kernel}, with ghosts)",
                 fontsize=10)
    fig.legend(loc="outside lower center", ncols=2, fontsize=8)
    _save(fig, paths[0])


def _align_zeros(ax, other):
    """Widen ``other``'s y limits (in its own scale, symlog included) so that its zero sits at the
    height of ``ax``'s: a twin axis' zero on the drawn zero line. Left alone unless both axes span
    zero."""
    def place(axis):  # the limits in scaled coordinates, and zero's fraction of the way up
        scale = axis.yaxis.get_transform()
        low, high = scale.transform(np.array([[v] for v in axis.get_ylim()])).ravel()
        zero = float(scale.transform(np.array([[0.0]]))[0, 0])
        return scale, low, high, (zero - low) / (high - low), zero

    _, _, _, fraction, _ = place(ax)
    scale, low, high, own, zero = place(other)
    if not (0.0 < fraction < 1.0 and 0.0 < own < 1.0):
        return
    if own < fraction:  # zero too low on ``other``: lower its bottom
        low = zero - fraction * (high - zero) / (1.0 - fraction)
    else:  # too high: raise its top
        high = zero + (1.0 - fraction) * (zero - low) / fraction
    other.set_ylim(*scale.inverted().transform(np.array([[low], [high]])).ravel())


def error_vs_time(table, paths):
    """Centre error (signed) and max |error| against time for every case of the table, one line per
    case labelled by its swept parameters: does accuracy fall off after the paper's t = 8 s? (A
    moving scene's: ``moving_error_vs_time``.)"""
    if _scene(table).moving:
        return moving_error_vs_time(table, paths)
    if not _completed(table):
        raise NothingToDraw(NO_CASE_COMPLETED)
    axes_names = case_axes(table)
    named = ["case"] if "case" in table.data_vars else []  # a grid's: its dimensions' settings blanked
    frame = without_unused(table[["centre_error", "max_abs_error", HAS_OUTPUT, *named]].to_dataframe()
                           .reset_index())
    frame = frame[frame[HAS_OUTPUT]]
    fig, (signed, largest) = plt.subplots(1, 2, figsize=(12, 5), layout="constrained")
    for k, (key, rows) in enumerate(frame.groupby(axes_names or ["time"], sort=False, dropna=False)):
        label = _label(dict(zip(axes_names, np.atleast_1d(key)))) if axes_names else "the case"
        style = {"color": f"C{k % 10}", "ls": ("-", "--", ":", "-.")[k // 10 % 4], "lw": 1.3}
        signed.plot(rows.time, rows.centre_error, marker=".", label=label, **style)
        largest.plot(rows.time, rows.max_abs_error, marker=".", **style)
    signed.axhline(0.0, color="0.5", lw=0.8)
    signed.set_ylabel("centre error, (T_exact - T) / Ti [%]")
    _log_scale(largest, "y")
    largest.set_ylabel("max |error| over evolving particles [% of Ti]")
    for ax in (signed, largest):
        ax.axvline(8.0, color="k", ls="--", lw=0.8)
        ax.set_xlabel("time [s] (dashed: the paper's last output, 8 s)")
        ax.grid(alpha=0.3, which="both")
    fig.legend(loc="outside right upper", fontsize=8)
    fig.suptitle("Error against time", fontsize=10)
    _save(fig, paths[0])


def _scene(table):
    """The scene of a table's cases (a study's cases share one, but a list may mix them: the first)."""
    scenes = table.scene.values if "scene" in table.dims else [table.attrs.get("scene", Case().scene)]
    return SCENES[str(np.atleast_1d(scenes)[0])]


def _pe_text(pe):
    return "0 (no flow)" if pe == 0 else f"{pe:g}"


def _scheme_styles(schemes):
    """{scheme: (colour, marker)}: distinct for up to 20 schemes (tab20's pairs for SPH's remedies)."""
    markers = "osD^v<>PX*"
    return {scheme: (matplotlib.colormaps["tab20"](k % 20), markers[k % len(markers)])
            for k, scheme in enumerate(sorted(schemes))}


def _pe_panels(pes, height, **shared):
    """(fig, axes): one panel per Pe, at most three to a row (axes a 2-D array, the spare panels
    hidden); ``shared``: plt.subplots' sharex / sharey."""
    columns = min(3, len(pes))
    rows = math.ceil(len(pes) / columns)
    fig, axes = plt.subplots(rows, columns, figsize=(4.4 * columns, height * rows), layout="constrained",
                             squeeze=False, **shared)
    for ax in axes.flat[len(pes):]:
        ax.set_visible(False)
    return fig, axes


def _label_edges(axes, xlabel, ylabel):
    """The x label on the bottom row of panels, the y label on the left column."""
    for ax in axes[-1]:
        ax.set_xlabel(xlabel)
    for ax in axes[:, 0]:
        ax.set_ylabel(ylabel)


def moving_error_vs_time(table, paths):
    """A moving scene's error against time: one panel per Pe, one colour per scheme, one line style
    per n, on the study's own output times (how fast each scheme loses accuracy as the flow
    winds the heat up and, for particles, disorders them)."""
    frame = moving_frame(table, ["max_abs_error"])
    if frame.empty:
        raise NothingToDraw(NO_CASE_COMPLETED)
    pes = sorted(frame.peclet.unique())
    styles = _scheme_styles(frame.scheme.unique())
    dashes = dict(zip(sorted(frame.n.unique()), ("-", "--", ":", "-.")))
    fig, axes = _pe_panels(pes, 3.6, sharex=True, sharey=True)
    for ax, pe in zip(axes.flat, pes):
        for (scheme, n), lines in frame[frame.peclet == pe].groupby(["scheme", "n"]):
            colour, marker = styles[scheme]
            lines = lines.sort_values("time")
            ax.plot(lines.time, lines.max_abs_error, color=colour, ls=dashes[n], marker=marker, ms=3, lw=1.1)
        ax.set_title(f"Pe = {_pe_text(pe)}", fontsize=9)
        _log_scale(ax, "y")
        ax.grid(alpha=0.3, which="both")
    _label_edges(axes, "time [s]", "max |error| [% of Ti - Tb]")
    handles = [matplotlib.lines.Line2D([], [], color=c, marker=m, ms=4, label=scheme)
               for scheme, (c, m) in styles.items()]
    handles += [matplotlib.lines.Line2D([], [], color="0.3", ls=ls, label=f"n = {n}") for n, ls in dashes.items()]
    fig.legend(handles=handles, loc="outside right upper", fontsize=8)
    fig.suptitle(f"{_scene(table).title}: max |error| against time", fontsize=10)
    _save(fig, paths[0])


def disorder_vs_time(table, paths):
    """The SPH particles' disorder against time (``moving.disorder``) at the Pe of the scene's own
    default case (else the highest at which SPH completed), one panel per measure, one colour per
    scheme, one line style per n: the largest over the smallest nearest-neighbour spacing,
    Brookshaw's relative error on |r|^2 (the disorder's own error), the consistent Laplacian's
    worst moment-matrix condition number, and the error they drive."""
    measures = {"spacing_ratio": "largest / smallest nearest-neighbour spacing",
                "quadratic_error": "Brookshaw's max |L(|r|^2) - 4| / 4",
                "moment_condition": "largest moment-matrix condition number",
                "max_abs_error": "max |error| [% of Ti - Tb]"}
    frame = moving_frame(table, [name for name in measures if name in table])
    frame = frame[frame.method == "sph"]
    if frame.empty or "spacing_ratio" not in frame:
        raise NothingToDraw("no SPH case of the study completed on a scene whose flow disorders the particles")
    scene = _scene(table)
    own = scene.peclet(Case(scene=scene.name))
    pe = own if own in set(frame.peclet) else frame.peclet.max()
    frame = frame[frame.peclet == pe]
    styles = _scheme_styles(frame.scheme.unique())
    dashes = dict(zip(sorted(frame.n.unique()), ("-", "--", ":", "-.")))
    fig, axes = plt.subplots(2, 2, figsize=(11.0, 7.5), layout="constrained", sharex=True)
    for ax, (name, words) in zip(axes.flat, measures.items()):
        for (scheme, n), lines in frame.groupby(["scheme", "n"]):
            lines = lines.sort_values("time")
            colour, marker = styles[scheme]
            ax.plot(lines.time, lines[name].where(np.isfinite(lines[name])), color=colour, ls=dashes[n],
                    marker=marker, ms=3, lw=1.0)
        ax.set_ylabel(words, fontsize=8)
        _log_scale(ax, "y")
        ax.grid(alpha=0.3, which="both")
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    handles = [matplotlib.lines.Line2D([], [], color=c, marker=m, ms=4, label=scheme)
               for scheme, (c, m) in styles.items()]
    handles += [matplotlib.lines.Line2D([], [], color="0.3", ls=ls, label=f"n = {n}") for n, ls in dashes.items()]
    fig.legend(handles=handles, loc="outside lower center", ncols=4, fontsize=8)
    fig.suptitle(f"{scene.title}, Pe = {_pe_text(pe)}: how the flow disorders the SPH particles "
                 "(an infinite condition number, collinear neighbours, is not drawn)", fontsize=10)
    _save(fig, paths[0])


def error_vs_peclet(table, paths):
    """``peclet_frame`` to its CSV (paths[0]), and drawn (paths[1]): max |error| at t_end against
    Pe, one panel per n, one line per scheme; Pe = 0 (no flow) drawn at the axis' left end. Where
    the lines cross, SPH's error (diffusion's alone) passes the grid schemes' (advection's)."""
    frame = write_csv(peclet_frame(table), paths[0])
    if frame.empty:
        raise NothingToDraw(NO_CASE_COMPLETED)
    scene = _scene(table)
    ns = sorted(frame.n.unique())
    styles = _scheme_styles(frame.scheme.unique())
    fig, axes = plt.subplots(1, len(ns), figsize=(4.2 * len(ns), 4.2), layout="constrained",
                             sharey=True, squeeze=False)
    flowing = frame[frame.peclet > 0]
    left = flowing.peclet.min() / 4 if len(flowing) else 1.0  # where Pe = 0 is drawn
    still_drawn = (frame.peclet == 0).any()
    # At Pe = 0 the schemes' errors may coincide: each is drawn a little apart (in log x).
    apart = {scheme: 1.1 ** (k - (len(styles) - 1) / 2) for k, scheme in enumerate(styles)}
    for ax, n in zip(axes[0], ns):
        for scheme, rows in frame[frame.n == n].groupby("scheme"):
            colour, marker = styles[scheme]
            moving = rows[rows.peclet > 0]
            ax.plot(moving.peclet, moving.max_abs_error, marker=marker, ms=4, color=colour, label=scheme,
                    mfc="none")
            still = rows[rows.peclet == 0]
            ax.plot(np.full(len(still), left * apart[scheme]), still.max_abs_error, marker=marker, ms=5,
                    ls="none", color=colour, mfc="none")
        if still_drawn:
            ax.axvline(left * 2.5, color="0.6", lw=0.6, ls=":")
        _log_scale(ax, "x")
        _log_scale(ax, "y")
        ax.set_title(f"n = {n}", fontsize=9)
        ax.set_xlabel(scene.peclet_words)
        ax.grid(alpha=0.3, which="both")
    axes[0][0].set_ylabel("max |error| at t_end [% of Ti - Tb]")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=4, fontsize=8)
    title = f"{scene.title}: error against the Peclet number at t_end" + (
        " (left of the dotted line: Pe = 0, no flow, the schemes drawn side by side)" if still_drawn else "")
    fig.suptitle("\n".join(textwrap.wrap(title, TITLE_CHARACTERS_PER_INCH * 4 * len(ns))), fontsize=10)
    _save(fig, paths[1])


def _paper_view(table):
    """The grid point of the paper's comparison: n closest to 41, the first value of any other axis
    but h_over_dx and ghost."""
    view = {}
    for d in table.case.dims:
        if d == "n":
            view[d] = table.n.values[np.argmin(np.abs(table.n.values - PAPER_N))]
        elif d not in ("h_over_dx", "ghost"):
            view[d] = table[d].values[0]
    return view


def fields_at_t_end(table, paths, cases_dir):
    """The temperature at t_end, side by side: the exact solution or reference, the most accurate
    grid scheme and the spectral method on their nodes, and SPH's particles drawn where the flow
    has carried them, coloured by T (bare, and the variant with the smallest error), zoomed onto
    where the heat is; at the Pe of the scene's own default case if the study has it (else the
    highest at which SPH completed) and the largest n at which bare SPH completed there."""
    frame = moving_frame(table, ["max_abs_error"])
    if frame.empty:
        raise NothingToDraw(NO_CASE_COMPLETED)
    final = frame.sort_values("time").groupby("case").tail(1)
    scene = _scene(table)
    sph = final[final.method == "sph"]
    chosen = sph if len(sph) else final
    own = scene.peclet(Case(scene=scene.name))
    pe = own if own in set(chosen.peclet) else chosen.peclet.max()
    chosen = chosen[chosen.peclet == pe]
    plain = chosen[chosen.scheme == chosen.scheme.str.split(",").str[0]]  # no remedy
    n = (plain if len(plain) else chosen).n.max()
    shown = final[(final.peclet == pe) & (final.n == n)].sort_values("max_abs_error")
    grids = shown[shown.method == "fd"].head(1)
    particles = shown[shown.method == "sph"]
    bare = particles[particles.scheme == particles.scheme.str.split(",").str[0]].head(1)
    best = particles[~particles.case.isin(bare.case)].head(1)
    shown = pd.concat([grids, shown[shown.method == "spectral"], bare, best])
    files = [(row.scheme, row.max_abs_error, read_named_case(Path(cases_dir) / f"{row.case}.nc"))
             for row in shown.itertuples()]
    first = files[0][2]
    t = float(first.time.values[-1])
    low, high = float(first.attrs["band_low"]), float(first.attrs["band_high"])
    x, y, reference = first.x_position.values[-1], _y_at_end(first), first.T_exact.values[-1]
    hot = np.abs(reference - low) > 0.05 * (high - low)
    pad = 3.0 * float(first.attrs["dx"])
    box = (x[hot].min() - pad, x[hot].max() + pad, y[hot].min() - pad, y[hot].max() + pad)
    style = {"cmap": "inferno", "vmin": low, "vmax": high}
    fig, axes = plt.subplots(1, len(files) + 1, figsize=(3.3 * (len(files) + 1), 3.9), layout="constrained",
                             squeeze=False)
    axes = axes[0]
    image = _field(axes[0], first, reference, style)
    axes[0].set_title("exact solution" if scene.has_exact else "reference (converged spectral)", fontsize=9)
    for ax, (scheme, error, ds) in zip(axes[1:], files):
        if ds.attrs["method"] == "sph":
            ax.set_facecolor(matplotlib.colormaps[style["cmap"]](0.0))
            ax.scatter(ds.x_position.values[-1].ravel(), _y_at_end(ds).ravel(), c=ds["T"].values[-1].ravel(),
                       s=1.5, linewidths=0, **style)
        else:
            _field(ax, ds, ds["T"].values[-1], style)
        ax.set_title(f"{scheme}\nmax |error| {error:.3g} % of Ti - Tb", fontsize=8)
    for ax in axes:
        ax.set_xlim(box[0], box[1])
        ax.set_ylim(box[2], box[3])
        ax.set_aspect("equal")
        ax.tick_params(labelsize=7)
    fig.colorbar(image, ax=axes.tolist(), shrink=0.8, label="T [degC]")
    fig.suptitle(f"{scene.title}: the temperature at t = {t:g} s, Pe = {_pe_text(pe)}, n = {n} "
                 "(particles where the flow carried them; zoomed onto the heat)", fontsize=10)
    _save(fig, paths[0])


def _y_at_end(ds):
    """y of each unknown at the last output time (a channel's particles keep theirs: y, x)."""
    y = ds.y_position.values
    return y[-1] if y.ndim == 3 else y


def _field(ax, ds, values, style):
    """``values`` of a case on its nodes (the lattice of a grid or spectral case), as an image."""
    return ax.pcolormesh(ds.x.values, ds.y.values, values, shading="nearest", **style)


def contours(table, paths, cases_dir):
    """The paper's Figs. 4-9, one file per output time: isotherms of the analytical solution
    (black) against SPH (dashed) with ghosts at the optimum h, without ghosts at that h, and
    conventional SPH (h/dx = 1, no ghosts), at the resolution closest to n = 41. The optimum is
    the grid's (``h_opt_grid``, smallest |centre error|); at either end of the scanned h/dx it is
    no optimum, and its panel says so. A panel whose case is not in the grid is left out (named
    under the panels), not drawn empty."""
    view = _paper_view(table)
    if True not in table.ghost:
        raise NothingToDraw("the grid has no case with ghosts, whose optimum h the contours show")
    h_opt = float(table.h_opt_grid.sel(**view, ghost=True))
    if math.isnan(h_opt):
        raise NothingToDraw(f"no case with ghosts completed{' at ' + _label(view) if view else ''}: "
                            "no optimum h to show")
    scanned = table.h_over_dx.values
    at_end = h_opt in (float(scanned.min()), float(scanned.max())) and len(scanned) > 1
    which = "smallest error of the scan, at its end" if at_end else "optimum"
    panels = [(f"SPH with ghosts, h/dx = {h_opt:g} ({which})", True, h_opt),
              (f"SPH without ghosts, h/dx = {h_opt:g}", False, h_opt),
              ("conventional SPH: h/dx = 1, no ghosts", False, CONVENTIONAL_H_OVER_DX)]
    files = {}  # each case file read once for all output times
    for _, ghost, h in panels:
        if h in table.h_over_dx and ghost in table.ghost:
            name = str(table.case.sel(**view, ghost=ghost, h_over_dx=h).values)
            files[ghost, h] = read_named_case(Path(cases_dir) / f"{name}.nc")
    missing = [f"h/dx = {h:g}, ghost = {str(ghost).lower()}" for _, ghost, h in panels
               if (ghost, h) not in files]
    panels = [panel for panel in panels if (panel[1], panel[2]) in files]
    for time, path in zip(table.time.values, paths):
        _contours_at(files, panels, view, float(time), path, missing)


def _contours_at(files, panels, view, time, path, missing=()):
    """One file of ``contours``: its panels at output ``time``; the cases ``missing`` from the grid
    named below them."""
    # Fixed margins (in inches, whatever the number of panels): square panels need no layout
    # engine (half of this figure's drawing time).
    width, height = 0.6 + 4.35 * max(1, len(panels)), 5.2
    title = f"Isotherms at t = {time:g} s ({'; '.join([_label(view)] * bool(view) + ['every 10 degC', 'errors in % of Ti'])})"
    if missing:
        title += "; not in the grid, not drawn: " + "; ".join(missing)
    title = textwrap.wrap(title, int(12 * width))
    headings = [textwrap.wrap(heading, 48) for heading, _, _ in panels]
    top = 1 - (0.2 + 0.22 * len(title) + 0.2 * max(map(len, headings), default=0)) / height
    fig, axes = plt.subplots(1, max(1, len(panels)), figsize=(width, height + 0.2 * (len(title) - 1)),
                             squeeze=False, gridspec_kw={"left": 0.6 / width, "right": 1 - 0.1 / width,
                                                         "bottom": 0.2, "top": top, "wspace": 0.22})
    axes = axes[0]
    if not panels:
        axes[0].set_axis_off()
    for ax, heading, (_, ghost, h) in zip(axes, headings, panels):
        ax.set_title("\n".join(heading), fontsize=10)
        ax.set_aspect("equal")
        ax.set_xlabel("x [cm]")
        ax.set_ylabel("y [cm]")
        ds = files[ghost, h]
        if "T" not in ds:
            ax.text(0.5, 0.5, f"no result: {ds.attrs['status']}", ha="center", transform=ax.transAxes)
            continue
        at = ds.sel(time=time)
        exact = ax.contour(ds.x, ds.y, at.T_exact, ISOTHERMS, colors="k", linewidths=1.2)
        ax.clabel(exact, fmt="%g", fontsize=7)
        ax.contour(ds.x, ds.y, at.T, ISOTHERMS, colors="C3", linewidths=1.2, linestyles="--")
        ax.set_xlabel(f"x [cm]\ncentre error {float(at.centre_error):+.3f} %, "
                      f"max |error| {float(at.max_abs_error):.3f} %", fontsize=9)
    handles = [plt.Line2D([], [], color="k"), plt.Line2D([], [], color="C3", ls="--")]
    fig.legend(handles, ["analytical", "SPH"], loc="lower center", ncols=2, fontsize=9)
    fig.suptitle("\n".join(title), fontsize=12 if len(panels) > 1 else 9)
    _save(fig, path)


def timing(table, paths):
    """``timing_frame`` to its CSV (paths[0]), and its build, solve and whole-case times drawn
    (paths[1]): one panel per resolution (log scale), with the whole-run times quoted from other
    machines beside n = 41."""
    frame = write_csv(timing_frame(table), paths[0])
    measured = frame[frame.source == MEASURED]
    if not (measured.get("status", pd.Series(dtype=str)) == "completed").any():
        raise NothingToDraw("no case of the compared settings (ghosts and none at their optimum h, "
                            "conventional SPH) completed: no time to draw")
    quoted = frame[frame.source != MEASURED]
    labels = list(dict.fromkeys(frame.configuration))
    resolutions = sorted(measured.n.unique())
    fig, axes = plt.subplots(1, len(resolutions), figsize=(max(9.0, 4.6 * len(resolutions)), 5.0),
                             sharey=True, squeeze=False, layout="constrained")
    bars = [("build_seconds", "build (measured)", "C0"), ("solve_seconds", "solve (measured)", "C1"),
            ("case_seconds", f"{CASE_SECONDS_LABEL} (measured)", "C2")]
    width, x = 0.2, np.arange(len(labels))
    for ax, n in zip(axes[0], resolutions):
        rows = measured[measured.n == n].set_index("configuration").reindex(labels)
        for k, (column, text, colour) in enumerate(bars):
            ax.bar(x + (k - 1.5) * width, rows[column], width, color=colour, label=text)
            for xi, v in zip(x, rows[column]):
                ax.text(xi + (k - 1.5) * width, v, f"{v:.2g}", ha="center", va="bottom", fontsize=6)
        if n == QUOTED_N:
            values = quoted.set_index("configuration").reindex(labels).case_seconds
            ax.bar(x + 1.5 * width, values, width, color="0.8", hatch="//", edgecolor="0.3",
                   label="whole run, quoted: paper (Matlab) and Rook et al. 2007 (implicit, AMD CPU)"
                         " - other machines")
            for xi, v in zip(x, values):
                ax.text(xi + 1.5 * width, v, f"{v:g}", ha="center", va="bottom", fontsize=6)
        ax.set_xticks(x, [label.replace(" (", "\n(") + ("" if math.isnan(h) or label.startswith("conv")
                                                           else f"\n(h/dx = {h:g})")
                          for label, h in zip(labels, rows.h_over_dx)], fontsize=8)
        _log_scale(ax, "y")
        ax.set_title(f"n = {n} ({n} x {n} particles)")
        ax.grid(axis="y", alpha=0.3, which="both")
    axes[0][0].set_ylabel("time [s]")
    handles = {text: h for ax in axes[0] for h, text in zip(*ax.get_legend_handles_labels())}
    fig.legend(handles.values(), handles.keys(), loc="outside lower center", ncols=2, fontsize=8)
    fig.suptitle("Ghosts vs no ghosts, each at its own optimum h, vs conventional SPH:\n"
                 "time on this machine",
                 fontsize=11)
    _save(fig, paths[1])


def _labelled(frame):
    """The points of ``speed_frame``'s ``frame`` that ``speed_vs_error`` labels by h/dx: the SPH
    points on the Pareto front, at most MAX_LABELS of them (evenly spread along it)."""
    front = frame[frame.pareto & (frame.method == "sph")]
    if len(front) > MAX_LABELS:
        front = front.iloc[np.unique(np.linspace(0, len(front) - 1, MAX_LABELS).round().astype(int))]
    return front


def moving_speed_vs_error(table, paths):
    """A moving scene's cost against accuracy: one panel per Pe (each its own problem, its own
    Pareto front), one colour and marker per scheme, marker size by n."""
    frame = write_csv(moving_speed_frame(table), paths[0])
    if frame.empty:
        raise NothingToDraw(NO_CASE_COMPLETED)
    pes = sorted(frame.peclet.unique())
    styles = _scheme_styles(frame.scheme.unique())
    sizes = dict(zip(sorted(frame.n.unique()), (14, 30, 60, 100, 150)))
    fig, axes = _pe_panels(pes, 3.8)
    for ax, pe in zip(axes.flat, pes):
        problem = frame[frame.peclet == pe]
        for scheme, points in problem.groupby("scheme"):
            colour, marker = styles[scheme]
            ax.scatter(points.max_abs_error, points.solve_seconds, marker=marker, s=points.n.map(sizes),
                       facecolors="none", edgecolors=colour, linewidths=1.1)
        front = problem[problem.pareto]
        ax.step(front.max_abs_error, front.solve_seconds, where="post", color="k", lw=1, alpha=0.6)
        _log_scale(ax, "x")
        _log_scale(ax, "y")
        ax.set_title(f"Pe = {_pe_text(pe)}", fontsize=9)
        ax.grid(alpha=0.3, which="both")
    _label_edges(axes, "max |error| at t_end [% of Ti - Tb]", "solve time [s]")
    handles = [matplotlib.lines.Line2D([], [], color=c, marker=m, ls="none", mfc="none", label=scheme)
               for scheme, (c, m) in styles.items()]
    handles += [matplotlib.lines.Line2D([], [], color="0.4", marker="o", ls="none", mfc="none",
                                        ms=math.sqrt(size), label=f"n = {n}") for n, size in sizes.items()
                if n in set(frame.n)]
    handles.append(matplotlib.lines.Line2D([], [], color="k", alpha=0.6, label="Pareto front of the panel"))
    fig.legend(handles=handles, loc="outside lower center", ncols=4, fontsize=8)
    fig.suptitle(f"{_scene(table).title}: cost against accuracy, one problem (Pe) a panel", fontsize=10)
    _save(fig, paths[1])


def speed_vs_error(table, paths):
    """``speed_frame`` to its CSV (paths[0]), and drawn (paths[1]): solve time against max |error|
    at each case's t_end for every completed case, one colour per combination of the swept text and
    true/false parameters (ghost, method, integrator, ...), one marker per resolution n; the Pareto
    front as a line, its SPH points labelled by their h/dx (``_labelled``); the legend beside the axes."""
    if _scene(table).moving:
        return moving_speed_vs_error(table, paths)
    frame = write_csv(speed_frame(table), paths[0])
    if frame.empty:
        raise NothingToDraw(NO_CASE_COMPLETED)
    # Series are the parameters that are text or true/false by nature (their Case default), not
    # numbers stored as text in the table (dt with rules such as "accurate", output times).
    defaults = Case()
    series = [a for a in case_axes(table) if isinstance(getattr(defaults, a, None), (str, bool))]
    markers = dict(zip(sorted(frame.n.unique()), "osD^vP*"))
    fig, ax = plt.subplots(figsize=(9.0, 5.5), layout="constrained")
    groups = frame.groupby(series, sort=False, dropna=False) if series else [((), frame)]
    for k, (key, rows) in enumerate(groups):
        label = _label(dict(zip(series, np.atleast_1d(key)))) or "every case"
        for n, points in rows.groupby("n"):
            ax.scatter(points.max_abs_error, points.solve_seconds, marker=markers[n], s=22,
                       facecolors="none", edgecolors=f"C{k}", linewidths=1.2,
                       label=label if n == rows.n.min() else None)
    for row in _labelled(frame).itertuples():
        ax.annotate(f"{row.h_over_dx:g}", (row.max_abs_error, row.solve_seconds), xytext=(3, 2),
                    textcoords="offset points", fontsize=7, color="0.25")
    front = frame[frame.pareto]
    ax.step(front.max_abs_error, front.solve_seconds, where="post", color="k", lw=1, alpha=0.6,
            label="Pareto front (nothing both faster and more accurate)")
    for n, marker in markers.items():
        ax.scatter([], [], marker=marker, facecolors="none", edgecolors="0.4", label=f"n = {n}")
    _log_scale(ax, "x")
    _log_scale(ax, "y")
    ax.set_xlabel("max |error| over evolving particles at t_end [% of Ti]")
    ax.set_ylabel("solve time (time stepping) [s]")
    labelled = "\n(SPH points on the front labelled by h/dx)" if len(_labelled(frame)) else ""
    ax.set_title(f"Cost against accuracy: every completed case{labelled}", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    fig.legend(fontsize=8, loc="outside right upper")
    _save(fig, paths[1])


def stability_map(table, paths):
    """Outcome of every case against dt / its exact stability limit (dt / Euler's limit for the
    implicit schemes, which have none), one row per case, grouped by integrator and in order of
    that ratio, each labelled by the swept parameters where it differs from most cases: the
    measured outcome filled, the expected one (a case's ``expect``) as an open marker around it."""
    names = ["case", "integrator", *OUTCOME_COLUMNS, "dt_used", "dt_limit", "dt_limit_euler",
             *(["expect"] if "expect" in table else [])]
    axes = [a for a in case_axes(table) if a not in ("integrator", "times")]
    frame = final_rows(table, list(dict.fromkeys(names + axes)))
    frame["outcome"] = outcome(frame)
    frame["ratio"] = frame.dt_used / frame.dt_limit.where(np.isfinite(frame.dt_limit), frame.dt_limit_euler)
    frame["label"] = _distinguishing(frame, axes)
    order = {name: k for k, name in enumerate(dict.fromkeys(frame.integrator))}
    frame = frame.sort_values(["integrator", "ratio"], key=lambda c: c.map(order) if c.name ==
                              "integrator" else c, kind="stable").reset_index(drop=True)
    fig, ax = plt.subplots(figsize=(10, 1.6 + 0.24 * len(frame)), layout="constrained")
    for y, row in enumerate(frame.itertuples()):
        marker, colour = OUTCOME_STYLE[row.outcome]
        ax.plot(row.ratio, y, marker, color=colour, ms=6)
        if getattr(row, "expect", "") in OUTCOME_STYLE:  # expect is free text; mark known outcomes
            marker, colour = OUTCOME_STYLE[row.expect]
            ax.plot(row.ratio, y, marker, mfc="none", mec=colour, ms=12, mew=1.1)
    for integrator, rows in frame.groupby("integrator", sort=False):
        ax.axhline(rows.index.max() + 0.5, color="0.6", lw=0.8)
        ax.text(1.01, rows.index.to_numpy().mean(), integrator, transform=ax.get_yaxis_transform(),
                va="center", fontsize=9, fontweight="bold")
    ax.set_yticks(range(len(frame)), frame.label, fontsize=7)
    ax.set_ylim(len(frame) - 0.5, -0.5)
    ax.axvline(1.0, color="k", ls="--", lw=1)
    _log_scale(ax, "x")
    ax.set_xlabel("dt / exact stability limit (implicit schemes: / Euler's limit)")
    ax.set_title(f"Outcome against time step ('accurate': max |error| < {ACCURATE_BELOW:g} % of "
                 f"Ti; 'overshoot': left its band by > {100 * OVERSHOOT_ABOVE:g} % of its width)",
                 fontsize=9)
    ax.grid(alpha=0.3, which="both", axis="x")
    handles = [plt.Line2D([], [], ls="none", marker=marker, color=colour)
               for marker, colour in OUTCOME_STYLE.values()]
    handles += [plt.Line2D([], [], ls="none", marker="o", mfc="none", mec="0.4", ms=12, mew=1.1),
                plt.Line2D([], [], color="k", ls="--", lw=1)]
    labels = [*OUTCOME_STYLE, "open: the expected outcome", "exact stability limit"]
    fig.legend(handles, labels, fontsize=8, loc="outside lower center", ncols=4)
    _save(fig, paths[0])


def _distinguishing(frame, axes):
    """Per row of ``frame``: the values of ``axes`` where the row differs from the most common
    value, as ``name = value`` (``-`` for a row with none), so that each case reads by what sets it
    apart."""
    common = {axis: frame[axis].astype(str).mode().iloc[0] for axis in axes}
    return [", ".join(f"{axis} = {value}" for axis in axes if not absent(getattr(row, axis))
                      and (value := str(getattr(row, axis))) != common[axis]) or "-"
            for row in frame.itertuples()]


# The drawing function of each registered figure (sphstudy.study.figures).
DRAW = {"fig3_error_vs_h": fig3_error_vs_h, "contours": contours, "timing": timing,
        "disorder_vs_time": disorder_vs_time, "fields_at_t_end": fields_at_t_end,
        "speed_vs_error": speed_vs_error, "stability_map": stability_map,
        "lattice_factor": lattice_factor, "error_vs_time": error_vs_time,
        "error_vs_peclet": error_vs_peclet}


def draw(figure, table, paths, cases_dir, refined=None):
    """Write ``figure``'s ``paths`` (its files, in order) from ``table``, and the case files in
    ``cases_dir`` or the refined optimum's CSV ``refined`` for a figure that reads them."""
    extra = {**({"cases_dir": cases_dir} if figure.reads_cases else {}),
             **({"refined": refined} if figure.refined else {})}
    DRAW[figure.name](table, paths, **extra)
