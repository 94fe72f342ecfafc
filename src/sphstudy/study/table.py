"""A study's table: its case files read into runs (pandas, one row per case and output time), then
gathered into one xarray Dataset with a dimension per swept parameter, and time; its rows at each
case's final time, and each case's outcome.

Data flow: config (sphstudy.study.configs) -> case files (the Snakefile) -> runs -> table -> optimum
(sphstudy.study.grid_optimum) -> figures (sphstudy.study.drawing).
"""
import functools
import math
from contextlib import ExitStack
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

from ..cases.case import PARAMETERS as CASE_PARAMETERS
from ..cases.case import UNITS, Case
from ..common.parameters import CaseError, canonical
from .configs import NOTE_KEYS, PARAMETERS, fills_product
from ..files.netcdf import CHECKSUM, CorruptFile, atomic_path, read_case, seal, verify
from .grid_optimum import OPTIMUM_VARIABLES, optimum_frame, with_optimum
from ..cases.names import case_from_name
from ..scenes import SCENES

# Per-time errors of every case file (docs/method.md, "Errors"), percent of Ti.
ERRORS = ("centre_error", "max_abs_error", "rms_error")
# Per-time flag of a table: true where the case has that output time (the table's times are the
# union of its cases').
HAS_OUTPUT = "has_output"
# Per-case times (s): solving, building, and the whole case in its process (solver's case_seconds:
# build, eigenvalues, stepping and the exact solution); NaN where a file lacks one.
TIMINGS = ("solve_seconds", "build_seconds", "case_seconds")
# How case files and tables say what they are (their `title` attribute).
CASE_TITLE = "sphstudy case "
TABLE_TITLE = "sphstudy study table"
# What says which file a case file is, never the table's (a study of one case has it in common).
OWN_ATTRIBUTES = ("title", CHECKSUM)
# Text per case kept in the table; other text (versions, host, date) only when common to all cases.
TEXT_VARIABLES = ("case", "status", "reason", *NOTE_KEYS)
# Text that says which code made a case: an attribute of the table when every case shares it, else
# a variable per case, so that a study of mixed code versions shows in its table.
CODE_TEXT = ("sphstudy_version", "sphstudy_commit", "python_version", "numpy_version",
             "scipy_version", "numba_version")
# Relative tolerance of an attribute derived from the parameters (``check_derived``) against its
# recomputation: the same code gives the same bits, a later version may round otherwise.
DERIVED_RTOL = 1e-12
# A completed case is "accurate" below this max |error| at t_end (percent of Ti), else "stable".
ACCURATE_BELOW = 1.0
# ... unless it left its band [band_low, band_high] by more than this fraction of the band on the way
# (max_overshoot): then "overshoot", whatever its error at t_end (Crank-Nicolson's ringing).
OVERSHOOT_ABOVE = 0.01


# A case file or table that is missing, unreadable, damaged or not sphstudy's (one line naming it):
# the readers' one kind of file error, io's.
StudyFileError = CorruptFile


def load_runs(folder):
    """Every case file under ``folder`` (recursively; study tables skipped) as a DataFrame with one
    row per case and output time (see ``read_runs``). Raises StudyFileError for a missing folder,
    and for a netCDF file that is not a readable sphstudy case file."""
    folder = Path(folder)
    if not folder.is_dir():
        raise StudyFileError(f"{folder}: no such folder of case files")
    paths = [path for path in sorted(folder.rglob("*.nc")) if _title(path) != TABLE_TITLE]
    return read_runs(paths)


def read_runs(paths, expected=None):
    """One row per case file and output time: ``path``, ``case`` (its canonical name), every Case
    parameter (``method`` and ``integrator`` among them: select SPH, FD or an integrator's rows
    with them), ``status``, ``time``, the per-time errors (percent), then every other scalar
    attribute (timings, stability limits, neighbour counts, versions, a failure's ``reason``).
    A failure record (status "unstable" or "refused") gives rows with NaN errors and timings.
    A parameter the case does not use (``Case.uses``: fd's laplacian and h_over_dx, SPH's
    advection, ...; what its name leaves out) is absent, NaN (``without_unused``).

    Each file must hold the case it is said to hold: ``expected[k]`` (a Case, e.g. a config's) for
    ``paths[k]`` when given, else the case its file name reads as (``case_from_name``), if it reads
    as one; every parameter of the Case rebuilt from the file's attributes is compared
    (``check_holds``). Raises StudyFileError, naming the path, for a file that is missing, not
    readable netCDF, not a sphstudy case file, damaged or edited (its checksum), or holding another
    case. ``frame.attrs["per_time"]`` names the per-time columns."""
    rows, per_time = [], list(ERRORS)
    expected = [None] * len(paths) if expected is None else list(expected)
    for path, said in zip(paths, expected):
        with _open(path, "rerun its case") as ds:
            if not (str(ds.attrs.get("title", "")).startswith(CASE_TITLE) and "status" in ds.attrs):
                raise StudyFileError(f"{path}: not a sphstudy case file (no title '{CASE_TITLE}<name>' "
                                     "and status attributes); move it out of the case files")
            verify(path)
            case = check_case_file(path, ds.attrs, said)
            series = {name: ds[name].values for name in ds.data_vars if ds[name].dims == ("time",)}
            times = ds["time"].values if "time" in ds.coords else case.times
            common = {"path": str(path), "case": case.name(), **case.parameters(),
                      "status": ds.attrs["status"]}
            others = {key: _plain(value) for key, value in ds.attrs.items()
                      if key not in common and np.ndim(value) == 0}
        per_time += [name for name in series if name not in per_time]
        for k, t in enumerate(times):
            rows.append({**common, "time": float(t),
                         **{name: float(values[k]) for name, values in series.items()}, **others})
    frame = pd.DataFrame(rows)
    leading = ["path", "case", *PARAMETERS, "status", "time", *per_time, *TIMINGS]
    frame = frame.reindex(columns=leading + [c for c in frame.columns if c not in leading])
    frame = without_unused(frame)
    frame.attrs["per_time"] = per_time
    return frame


@functools.lru_cache(maxsize=None)
def _case_named(name):
    """The Case of case name ``name`` (None for a name that is no case's)."""
    try:
        return case_from_name(name)
    except CaseError:
        return None


def without_unused(frame):
    """``frame`` (rows naming their ``case``) with each parameter absent, NaN, in the rows of the
    cases that do not use it (``Case.uses``, by which the case names leave it out too): fd's
    laplacian, h_over_dx and ghost, SPH's advection, a fixed dt's dt_fraction, ... A row whose
    ``case`` is no case name is left as it is."""
    if "case" not in frame or frame.empty:
        return frame
    cases = {name: _case_named(str(name)) for name in frame["case"].unique()}
    frame = frame.copy()
    for name in [c for c in frame.columns if c in CASE_PARAMETERS]:
        used = frame["case"].map({key: case is None or case.uses(name)[0] for key, case in cases.items()})
        if not used.all():
            frame[name] = frame[name].where(used.to_numpy(dtype=bool))
    return frame


def _with_unused(frame):
    """``frame`` (from ``read_runs``) with every parameter at the value its case holds, used or not
    (an unused one at its default): where the cases sit on a grid."""
    frame = frame.copy()
    cases = {name: _case_named(str(name)) for name in frame["case"].unique()}
    if None in cases.values():
        return frame
    for name in [c for c in frame.columns if c in CASE_PARAMETERS]:
        frame[name] = pd.Series([getattr(cases[key], name) for key in frame["case"]], index=frame.index,
                                dtype=object).infer_objects()
    return frame


def check_case_file(path, attrs, expected=None):
    """The Case that the attributes ``attrs`` of the sealed case file at ``path`` give, checked as
    the table checks a file beyond its seal: valid parameters, the case ``expected`` (None: the
    case its file name says; ``check_holds``), the attributes that derive from them
    (``check_derived``). Raises StudyFileError in one line naming ``path``."""
    try:
        case = Case(**{name: _plain(attrs[name]) for name in PARAMETERS if name in attrs})
    except CaseError as error:
        raise StudyFileError(f"{path}: its parameters are not a valid case: {error}") from None
    check_holds(path, case, expected)
    check_derived(path, case, attrs)
    return case


def check_holds(path, case, expected=None):
    """Raise StudyFileError (one line naming ``path`` and the first differing parameter) unless the
    file at ``path``, whose attributes give ``case``, holds ``expected`` (None: the case its file name
    reads as; a name that is no case name, e.g. one given to ``sphstudy run -o``, says nothing).
    Every parameter is compared but those no name holds (``allow_large``: a permission to run,
    which a batch grants, not part of a result)."""
    said_by = "the config" if expected is not None else "its file name"
    if expected is None:
        try:
            expected = case_from_name(Path(path).stem)
        except CaseError:
            return
    for name, declared in CASE_PARAMETERS.items():
        if declared.in_name and getattr(case, name) != getattr(expected, name):
            raise StudyFileError(
                f"{path}: holds another case than {said_by} says ({expected.name()}): {name} = "
                f"{_shown(getattr(case, name))} in the file, {_shown(getattr(expected, name))} expected; "
                "rerun its case")


def check_derived(path, case, attrs):
    """Raise StudyFileError (one line naming ``path`` and the attribute) unless each attribute of
    ``attrs`` that derives from the parameters of ``case`` alone holds what they give: the spacing
    dx, the band, SPH's smoothing length h, a moving scene's Peclet number. The checksum says the
    file is as its writer sealed it, not that a value resealed by hand (peclet = 1e6 on an
    alpha = 0.001 case) is what the parameters give; the table and its figures read them."""
    scene = SCENES[case.scene]
    derived = {"dx": case.dx, **dict(zip(("band_low", "band_high"), scene.band(case)))}
    if case.method == "sph":
        derived["h"] = case.h
    if scene.moving:
        derived["peclet"] = scene.peclet(case)
    for name, value in derived.items():
        if name not in attrs:
            continue
        try:
            held = float(attrs[name])
        except (TypeError, ValueError):
            held = math.nan
        if not math.isclose(held, value, rel_tol=DERIVED_RTOL):
            raise StudyFileError(f"{path}: {name} = {_shown(_plain(attrs[name]))} in the file, but its "
                                 f"parameters give {_shown(value)}; rerun its case")


def read_named_case(path):
    """``io.read_case`` of a case file (its checksum verified) that also holds the case its file
    name says (``check_case_file``), e.g. for the contours drawn from it."""
    ds = read_case(path)
    check_case_file(path, ds.attrs)
    return ds


def _shown(value):
    return ("true" if value else "false") if isinstance(value, bool) else canonical(value)


def _open(path, remedy):
    """``path`` opened with xarray; StudyFileError naming it if it is missing or not netCDF."""
    if not Path(path).is_file():
        raise StudyFileError(f"{path}: no such file")
    try:
        return xr.open_dataset(path, engine="netcdf4", decode_timedelta=False)
    except (OSError, ValueError, RuntimeError):
        raise StudyFileError(f"{path}: not a readable netCDF file (truncated or empty?); delete it "
                             f"and {remedy}") from None


def _title(path):
    """The title attribute of a netCDF file ('' for a file that is not readable netCDF)."""
    try:
        with xr.open_dataset(path, engine="netcdf4", decode_timedelta=False) as ds:
            return str(ds.attrs.get("title", ""))
    except (OSError, ValueError, RuntimeError):
        return ""


def _plain(value):
    return value.item() if isinstance(value, np.generic) else value


# A report of missing case files names this many of them.
MISSING_NAMED = 3


def build_table(study, cases_dir):
    """The table of ``study`` from its case files in ``cases_dir``, with the optimum located.
    Missing case files are reported (how many, and the first names) before any file is read."""
    paths = [Path(cases_dir) / f"{case.name()}.nc" for case in study.cases]
    missing = [path.name for path in paths if not path.is_file()]
    if missing:
        more = ", ..." if len(missing) > MISSING_NAMED else ""
        raise StudyFileError(f"{len(missing)} of {len(paths)} case files missing in {cases_dir}: "
                             f"{', '.join(missing[:MISSING_NAMED])}{more}; run their cases first")
    grid = set(study.grid)
    if grid:  # a grid with extra cases beside it: the table is the grid's (see extra_table)
        kept = [(path, case) for path, case in zip(paths, study.cases) if path.stem in grid]
        runs = read_runs([path for path, _ in kept], expected=[case for _, case in kept])
        return with_optimum(make_table(runs, study.grid_axes, study.notes))
    runs = read_runs(paths, expected=study.cases)
    return with_optimum(make_table(runs, study.axes, study.notes))


def extra_table(study, cases_dir):
    """The extra cases a config lists beside its grid, as a list of cases (one dimension
    ``case``), or None when the study is all grid or all list."""
    grid = set(study.grid)
    if not grid:
        return None
    paths = [Path(cases_dir) / f"{case.name()}.nc" for case in study.cases if case.name() not in grid]
    return make_table(read_runs(paths), study.axes, study.notes)


def make_table(runs, axes, notes=None):
    """``runs`` (from read_runs) as an xarray Dataset.

    When the cases fill the Cartesian product of ``axes`` (a grid) the table has one dimension per
    axis, and time; otherwise (a list of cases) one dimension ``case``, with the axes as coordinates
    along it. The per-time errors also run along time; every numeric per-case quantity (timings,
    stability limits, neighbour counts, ...) and the text of TEXT_VARIABLES (case name, status, a
    failure's reason, the notes given by case name) do not. HAS_OUTPUT marks the (case, time)
    points that are one of the case's own output times. Parameters that do not vary, and text
    common to every case, become global attributes (not a case file's title and checksum, which a
    table of one case would otherwise take).

    A parameter a case does not use (``without_unused``) is absent: along ``case`` its coordinate
    is NaN (a number) or '' (text; a flag as 'true'/'false'); a parameter common to the cases that
    use it is an attribute, one no case uses is none. A grid keeps its dimensions: a case sits at
    the point of an axis it does not use that holds its default (the axis' only value then, since
    a case must leave an unused parameter at its default).
    """
    runs = _with_unused(runs) if "case" in runs else runs.copy()
    paths = runs.drop_duplicates(["case", "path"]) if "path" in runs else runs.iloc[:0]
    twice = paths[paths.duplicated("case", keep=False)]
    if len(twice):
        first = twice[twice.case == twice.case.iloc[0]]
        raise StudyFileError(f"{', '.join(first.path)}: hold the same case {first.case.iloc[0]}; "
                             "keep one of them")
    for key in NOTE_KEYS:
        if notes and any(key in note for note in notes.values()):
            runs[key] = [notes.get(name, {}).get(key, "") for name in runs["case"]]
    axes = list(axes)
    for axis in axes:
        if any(isinstance(value, tuple) for value in runs[axis]) or runs[axis].map(type).nunique() > 1:
            runs[axis] = runs[axis].map(canonical)  # e.g. times, or dt mixing numbers and rules
    one_per_case = runs.drop_duplicates("case")
    grid = fills_product([list(one_per_case[a]) for a in axes])
    index = axes if grid else ["case"]
    runs[HAS_OUTPUT] = True
    per_time = [*runs.attrs.get("per_time", ERRORS), HAS_OUTPUT]
    mixed = [c for c in CODE_TEXT if c in runs and one_per_case[c].nunique() > 1]
    per_case = [c for c in runs.columns if c not in index and (c in (*TEXT_VARIABLES, *mixed) or (
        c not in (*PARAMETERS, *per_time, "time") and pd.api.types.is_numeric_dtype(runs[c])))]
    by_time = runs.set_index(index + ["time"])[per_time].to_xarray()
    shown = without_unused(one_per_case)
    listed = one_per_case if grid else one_per_case.assign(**{axis: _coordinate(shown[axis]) for axis in axes})
    by_case = listed.set_index(index)[per_case + ([] if grid else axes)].to_xarray()
    table = xr.merge([by_time, by_case], join="outer").set_coords([] if grid else axes)
    for name in (*TEXT_VARIABLES, *mixed):
        if name in table:
            table[name] = table[name].fillna("").astype(str)
    table[HAS_OUTPUT] = table[HAS_OUTPUT].fillna(False).astype(bool)
    # a parameter by the cases that use it
    values = {c: shown[c].dropna() if c in CASE_PARAMETERS else shown[c] for c in shown.columns}
    constant = [c for c in one_per_case.columns if c not in axes and c not in per_case
                and c not in per_time and c not in ("time", "path", "case", *OWN_ATTRIBUTES)
                and values[c].map(repr).nunique() == 1]
    table.attrs = {"title": TABLE_TITLE,
                   **{c: _attribute(values[c].iloc[0]) for c in constant}}
    for name in table.variables:
        table[name].attrs.update(_describe(name))
    return table


def _coordinate(values):
    """A list's coordinate along ``case`` from ``values`` (one per case, NaN where absent): numbers
    as they are, absent ones NaN; text and flags as text ('true'/'false'), absent ones ''."""
    if values.notna().all() or (pd.api.types.is_numeric_dtype(values)
                                and not pd.api.types.is_bool_dtype(values)):
        return values
    return values.map(lambda value: "" if _is_absent(value) else _shown(value)).astype(str)


def _is_absent(value):
    return value is None or (isinstance(value, float) and math.isnan(value))


def case_axes(table):
    """The swept parameters of a table: its dimensions (grid) or the coordinates along ``case``."""
    if "case" not in table.dims:
        return list(table.case.dims)
    return [name for name in table.coords if name != "case" and table[name].dims == ("case",)]


def final_rows(table, names):
    """A DataFrame with one row per case: the swept parameters and ``names``, per-time variables at
    the case's own final output time (cases of a list may end at different times), a name that did
    not vary from the table's attributes (NaN where no case has it, e.g. in older files)."""
    present = [name for name in names if name in table]
    final = table[present].reset_coords()
    final = final.assign({name: at_t_end(final[name]) for name in present if "time" in final[name].dims})
    frame = final.drop_dims("time").to_dataframe().reset_index()
    for name in names:
        if name not in present:
            frame[name] = table.attrs.get(name, math.nan)
    return without_unused(frame)


def at_t_end(values):
    """``values`` at each case's last output time: its last finite entry along time (NaN for a
    failed case)."""
    steps = xr.DataArray(np.arange(values.sizes["time"]), dims="time")
    return values.isel(time=(values.notnull() * steps).argmax("time")).drop_vars("time")


# The columns of final_rows that outcome reads.
OUTCOME_COLUMNS = ("status", "max_abs_error", "max_overshoot", "band_low", "band_high")


def outcome(frame):
    """Per row of ``final_rows`` (with OUTCOME_COLUMNS): the status of
    a failed case, else "overshoot" (it left its maximum-principle band by over OVERSHOOT_ABOVE
    of the band's width), "accurate" (max |error| at the final time below ACCURATE_BELOW percent of Ti) or
    "stable"."""
    good = np.where(frame.max_abs_error < ACCURATE_BELOW, "accurate", "stable")
    rings = frame.max_overshoot > OVERSHOOT_ABOVE * (frame.band_high - frame.band_low)
    completed = np.where(rings, "overshoot", good)
    return pd.Series(np.where(frame.status == "completed", completed, frame.status), index=frame.index)


def _attribute(value):
    """A value as a netCDF attribute: booleans as 0/1, tuples as arrays, None as ''."""
    if isinstance(value, (bool, np.bool_)):
        return int(value)
    if isinstance(value, tuple):
        return np.array(value)
    return "" if value is None else value


def _describe(name):
    """The units of a table variable, where it has any."""
    if name in UNITS:
        return {"units": UNITS[name]}
    if name in ERRORS or name == "centre_error_at_h_opt":
        return {"units": "percent"}
    if name.endswith("_seconds") or name.startswith("dt_limit") or name in ("time", "dt_used",
                                                                            "failed_time"):
        return {"units": "s"}
    if name.startswith("lambda"):
        return {"units": "s-1"}
    if name in ("dx", "h"):
        return {"units": "cm"}
    return {}


def write_table(table, path, csv=None, optimum=None, extra=None):
    """Write the table to netCDF, and optionally its rows (one per case and its own output times)
    and its optimum to CSV files: all or none (each to a temporary file, renamed at the end). The
    rows of ``extra`` (extra_table: the cases listed beside a grid) follow the grid's in the CSV."""
    with ExitStack() as stack:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        sealed = stack.enter_context(atomic_path(path))
        table.to_netcdf(sealed, engine="netcdf4", format="NETCDF4")
        seal(sealed)
        if csv is not None:
            rows = table.drop_vars([v for v in OPTIMUM_VARIABLES if v in table]).to_dataframe()
            rows = without_unused(rows[rows.pop(HAS_OUTPUT)].reset_index())
            if extra is not None:
                more = extra.to_dataframe()
                more = without_unused(more[more.pop(HAS_OUTPUT)].reset_index())
                rows = pd.concat([rows, more], ignore_index=True)
            rows.to_csv(stack.enter_context(atomic_path(csv)), index=False)
        if optimum is not None:
            optimum_frame(table).to_csv(stack.enter_context(atomic_path(optimum)), index=False)


def load_table(path_or_folder):
    """A study table: ``errors.nc`` itself, or the ``errors.nc`` inside a folder (results/<name>).
    Raises StudyFileError for a missing or unreadable file, or one that is not a study table."""
    path = Path(path_or_folder)
    path = path / "errors.nc" if path.is_dir() else path
    with _open(path, "rerun sphstudy table") as ds:
        if ds.attrs.get("title") != TABLE_TITLE:
            raise StudyFileError(f"{path}: not a sphstudy study table (title {ds.attrs.get('title', '')!r}, "
                                 f"not {TABLE_TITLE!r}); give the table that sphstudy table writes")
        verify(path)
        return ds.load()


def grid_axes(table):
    """The grid axes of a table: its dimensions but time (none for a list of cases)."""
    return [] if "case" in table.dims else case_axes(table)
