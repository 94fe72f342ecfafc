"""Nothing wrong accepted as right: a file holds the case its name says, its checksum covers its
attributes, and cases that are not cases are refused when they are planned."""
import functools
import math

import netCDF4
import pytest
import xarray as xr
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from sphstudy import Case, CaseError, write_case
from sphstudy.cases.case import MAX_NAME_BYTES, PARAMETERS
from sphstudy.cli import case_from_args, main, parser
from sphstudy.study.configs import load_study
from sphstudy.files.netcdf import CHECKSUM, FIELDS_ONLY_CHECKSUM, CorruptFile, content_digest, fields_digest, verify
from sphstudy.sph.kernels import KERNELS
from sphstudy.cases.names import case_from_name, cli_args
from sphstudy.scenes import SCENES
from sphstudy.running.solver import case_attributes
from sphstudy.study.table import StudyFileError, build_table, load_runs, read_runs


def _record(case, path, **attrs):
    """A failure record of ``case`` (its parameters and status, no fields) written to ``path``."""
    data = xr.Dataset(attrs={"title": f"sphstudy case {case.name()}", **case_attributes(case),
                             "status": "unstable", "reason": "dt too large", **attrs})
    return write_case(data, path)


def _one_line(text, *words):
    assert "\n" not in text.strip() and "Traceback" not in text
    for word in words:
        assert word in text


TINY = dict(n=11, t_end=1.0, dt=0.01, times=(0.5,))


def valid(scene):
    """What a scene's cases need beyond the defaults: the moving scene a spot that stays away from
    its plates (a small alpha), a Runge-Kutta integrator and a spacing that resolves the spot
    (n = 21: dx <= sigma0)."""
    return {"alpha": 1e-3, "integrator": "rk4", "n": 21} if SCENES[scene].moving else {}


# -- 1. every file holds the case its name says ---------------------------------------------------

def test_a_plate_written_under_a_disks_name_is_refused_by_the_table(tmp_path):
    study = load_study({"name": "t", "cases": [{"scene": "disk", **TINY, "times": [0.5]}]})
    (disk,) = study.cases
    path = _record(Case(**TINY), tmp_path / f"{disk.name()}.nc")
    with pytest.raises(StudyFileError) as caught:
        build_table(study, tmp_path)
    _one_line(str(caught.value), str(path), "scene = plate", "disk")


@pytest.mark.parametrize("changed, first", [({"n": 21}, "n = 11"), ({"Ti": 50.0}, "Ti = 100")])
def test_a_file_whose_name_says_another_case_is_refused(tmp_path, changed, first):
    said = Case(**{**TINY, **changed})
    _record(Case(**TINY), tmp_path / f"{said.name()}.nc")
    with pytest.raises(StudyFileError) as caught:
        load_runs(tmp_path)
    _one_line(str(caught.value), f"{said.name()}.nc", first)


def test_an_attribute_edited_and_resealed_is_still_caught_by_the_name(tmp_path):
    case = Case(**TINY)
    path = _record(case, tmp_path / f"{case.name()}.nc")
    with netCDF4.Dataset(path, "a") as nc:
        nc.setncattr("Ti", 50.0)
        nc.setncattr(CHECKSUM, content_digest(nc))  # a forger who knows the seal
    verify(path)
    with pytest.raises(StudyFileError, match="Ti = 50"):
        read_runs([path])


def test_a_case_file_swapped_under_another_name_is_not_drawn(tmp_path):
    from sphstudy.study.table import read_named_case
    disk = Case(scene="disk", **TINY)
    path = _record(Case(**TINY), tmp_path / f"{disk.name()}.nc")
    with pytest.raises(StudyFileError) as caught:
        read_named_case(path)  # what the contours read
    _one_line(str(caught.value), str(path), "scene = plate")


def test_a_file_holding_its_named_case_is_read(tmp_path):
    case = Case(**TINY)
    path = _record(case, tmp_path / f"{case.name()}.nc")
    runs = read_runs([path], expected=[case])
    assert set(runs.case) == {case.name()}


def test_two_files_of_one_case_are_one_line(tmp_path):
    case = Case(**TINY)
    _record(case, tmp_path / f"{case.name()}.nc")
    (tmp_path / "copy.nc").symlink_to(tmp_path / f"{case.name()}.nc")
    from sphstudy.study.table import make_table
    with pytest.raises(StudyFileError) as caught:
        make_table(load_runs(tmp_path), ["n"])
    _one_line(str(caught.value), "copy.nc", "same case")


NOT_GIVEN = object()  # a drawn parameter left out: the case takes its default (the scene's, the method's)


def _scene_cases(scene):
    """Valid-looking cases of ``scene``: every parameter the scene and its methods use, each not
    given (its default), its declared default or a drawn value."""
    uses = SCENES[scene].uses
    maybe = lambda name, values: st.one_of(  # noqa: E731
        st.just(NOT_GIVEN), st.just(PARAMETERS[name].default), values)
    fields = dict(
        method=maybe("method", st.just("fd")),
        n=st.integers(3, 60),
        h_over_dx=st.floats(0.5, 8.0, exclude_min=True),
        h_wall_ratio=maybe("h_wall_ratio", st.floats(0.7, 4.0)),
        h_blend=maybe("h_blend", st.floats(0.5, 10.0)),
        ghost=st.booleans(),
        kernel=st.sampled_from(sorted(KERNELS)),
        laplacian=st.sampled_from(["brookshaw", "consistent"]),
        integrator=st.sampled_from(["euler", "leapfrog", "rk4", "crank_nicolson", "backward_euler"]),
        dt=st.sampled_from([0.001, 0.01, 0.25, "auto", "accurate"]),
        t_end=st.sampled_from([0.5, 1.0, 2.0, 8.0]),
        times=st.sampled_from([None, (0.5,), (0.25, 0.5), (0.5, 1.0)]),
        alpha=maybe("alpha", st.floats(1e-2, 1e2)),
        Ti=st.floats(-1e3, 1e3).filter(lambda t: abs(t) > 1e-3),
        dt_fraction=maybe("dt_fraction", st.floats(0.01, 2.0)),
        allow_unstable=st.booleans(),
        jitter=maybe("jitter", st.floats(0.0, 0.49)),
        seed=maybe("seed", st.integers(0, 2**63 - 1)),
        allow_large=st.booleans(),
    )
    if "L" in uses:
        fields["L"] = maybe("L", st.floats(1.0, 100.0))
    if "R" in uses:
        fields["R"] = maybe("R", st.floats(0.1, 100.0))
    for name in ("Tb", "T_inf"):  # zero or of a normal size (tiny ones are refused: test 3)
        if name in uses:
            fields[name] = maybe(name, st.floats(-1e3, 1e3).filter(lambda t: t == 0 or abs(t) > 1e-3))
    for name in ("k", "hc"):
        if name in uses:
            fields[name] = maybe(name, st.floats(0.05, 5.0))
    if "gamma" in uses:
        fields["gamma"] = maybe("gamma", st.floats(0.0, 3.0))
    if SCENES[scene].moving:  # a spot far from the plates, stepped by a Runge-Kutta record, on
        # the lattice with one h (the moving scene refuses jitter and a varying h)
        fields.update(jitter=st.just(0.0), seed=st.just(PARAMETERS["seed"].default),
                      h_wall_ratio=st.just(1.0), h_blend=st.just(PARAMETERS["h_blend"].default))
        fields.update(alpha=st.floats(1e-4, 1e-2), integrator=st.sampled_from(["euler", "rk4", "ssp_rk3"]),
                      dt=st.sampled_from([0.01, 0.25, "auto"]), n=st.integers(6, 60),
                      sigma0=maybe("sigma0", st.floats(0.5, 1.5)),
                      c0x=maybe("c0x", st.floats(0.0, 19.0)), c0y=maybe("c0y", st.floats(-3.0, 3.0)),
                      advection=maybe("advection", st.sampled_from(["weno5", "comoving"])))
    if scene == "cellular":  # a periodic box: no walls to image, no grid moving with the cells, the
        # spot inside the box (L > 10 cm > c0, so not the flat default L) and resolved (n >= L / sigma0)
        fields.update(ghost=st.just(False), L=st.one_of(st.just(NOT_GIVEN), st.floats(12.0, 30.0)),
                      c0x=maybe("c0x", st.floats(0.0, 9.9)), c0y=maybe("c0y", st.floats(0.0, 9.9)),
                      advection=maybe("advection", st.sampled_from(["weno5", "muscl"])))
    return st.fixed_dictionaries(fields).map(lambda drawn: _only_what_is_used(scene, drawn))


@functools.cache
def _default_case(scene):
    """The case of ``scene`` with nothing given: its own defaults."""
    return Case(scene=scene)


def _only_what_is_used(scene, drawn):
    """``drawn`` without the parameters left out and those that its other values leave unused (a
    case refuses them otherwise; left out, they take their defaults), its output times within
    t_end, and a cellular box resolving its spot, so that most draws are cases."""
    drawn = {name: value for name, value in drawn.items() if value is not NOT_GIVEN}
    unused = []
    if drawn.get("method", PARAMETERS["method"].default) == "fd":
        unused += ["h_over_dx", "kernel", "laplacian", "h_wall_ratio", "h_blend", "jitter", "seed", "ghost"]
        if SCENES[scene].moving and drawn.get("advection") != "comoving":
            drawn["integrator"] = "ssp_rk3"  # a grid scheme's CFL limit is SSP-RK3's
    else:
        unused.append("advection")
    if drawn.get("dt") != "auto":
        unused.append("dt_fraction")
    if drawn.get("h_wall_ratio", 1.0) == 1.0:
        unused.append("h_blend")
    if drawn.get("jitter", 0.0) == 0.0:
        unused.append("seed")
    drawn = {name: value for name, value in drawn.items() if name not in unused}
    if drawn.get("times") is not None:
        drawn["times"] = tuple(t for t in drawn["times"] if t <= drawn["t_end"]) or None
    if scene == "cellular":
        default = _default_case(scene)
        drawn["n"] = max(drawn["n"], math.ceil(drawn.get("L", default.L) / drawn.get("sigma0", default.sigma0)))
    return drawn


@pytest.mark.parametrize("scene", sorted(SCENES))
@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.filter_too_much,
                                                                  HealthCheck.too_slow])
@given(data=st.data())
def test_the_command_line_of_a_case_gives_it_back(scene, data):
    given_ = data.draw(_scene_cases(scene))
    if "L" in given_ and "H" in SCENES[scene].uses:
        given_["H"] = given_["L"]  # a whole multiple of dx
    try:
        case = Case(scene=scene, **given_)
    except CaseError:
        assume(False)
    assert case_from_args(parser().parse_args(["run", *cli_args(case)])) == case
    assert case_from_name(case.name(), allow_large=case.allow_large) == case


# -- 2. attributes inside the checksum -------------------------------------------------------------

@pytest.mark.parametrize("name, value", [("Ti", 50.0), ("status", "completed"), ("n", 21),
                                         ("solve_seconds", 0.0)])
def test_an_edited_attribute_fails_the_checksum(tmp_path, capsys, name, value):
    case = Case(**TINY)
    path = _record(case, tmp_path / f"{case.name()}.nc", solve_seconds=1.5)
    verify(path)
    with netCDF4.Dataset(path, "a") as nc:
        nc.setncattr(name, value)
    with pytest.raises(CorruptFile) as caught:
        verify(path)
    _one_line(str(caught.value), str(path), CHECKSUM)
    assert main(["info", str(path)]) == 2
    assert "checksum: FAILED" in capsys.readouterr().out
    with pytest.raises(StudyFileError):
        load_runs(tmp_path)


def test_an_edited_variable_attribute_fails_the_checksum(tmp_path):
    ds = xr.Dataset({"T": ("x", [1.0, 2.0], {"units": "degree_Celsius"})}, attrs={"title": "t"})
    path = write_case(ds, tmp_path / "f.nc")
    with netCDF4.Dataset(path, "a") as nc:
        nc.variables["T"].setncattr("units", "K")
        assert fields_digest(nc)  # the values themselves are unchanged
    with pytest.raises(CorruptFile):
        verify(path)


def test_a_file_sealed_over_its_fields_only_needs_a_rerun(tmp_path):
    case = Case(**TINY)
    path = _record(case, tmp_path / f"{case.name()}.nc")
    with netCDF4.Dataset(path, "a") as nc:  # as older sphstudy versions sealed
        nc.delncattr(CHECKSUM)
        nc.setncattr(FIELDS_ONLY_CHECKSUM, fields_digest(nc))
    with pytest.raises(CorruptFile) as caught:
        verify(path)
    _one_line(str(caught.value), str(path), "older sphstudy", "rerun its case")


# -- 3. Ti = the wall temperature; subnormal temperatures ------------------------------------------

@pytest.mark.parametrize("scene", sorted(SCENES))
def test_ti_equal_to_the_wall_temperature_is_not_a_case(scene):
    wall = next(name for name in ("Tb", "T_inf") if name in SCENES[scene].uses)
    fine = Case(scene=scene, **{wall: 25.0}, **valid(scene), t_end=1.0)
    assert SCENES[scene].held_temperature(fine) == 25.0  # the parameter is the scene's wall
    with pytest.raises(CaseError) as caught:
        Case(scene=scene, Ti=25.0, **{wall: 25.0}, **valid(scene), t_end=1.0)
    _one_line(str(caught.value), "Ti", wall)


@pytest.mark.parametrize("name", ["Ti", "Tb", "T_inf"])
@pytest.mark.parametrize("value", [1e-320, -5e-324, 1e-101, -2.2e-308])
def test_tiny_nonzero_temperatures_are_refused(name, value):
    scene = "convective_plate" if name == "T_inf" else "plate"
    with pytest.raises(CaseError) as caught:
        Case(scene=scene, **{name: value})
    _one_line(str(caught.value), name, "1e-100")
    assert Case(scene=scene, **{name: 1e-100 if name != "Ti" else -1e-100}).name()


# -- 4. refused at planning ------------------------------------------------------------------------

@pytest.mark.parametrize("kernel", sorted(KERNELS))
def test_the_consistent_laplacian_needs_the_diagonal_neighbours(kernel):
    reach = math.sqrt(2.0) / KERNELS[kernel].support_factor  # the diagonal neighbour at sqrt(2) dx
    for h_over_dx in (reach, reach * (1 + 1e-9)):  # out of reach, then in reach with a weight ~0
        with pytest.raises(CaseError) as caught:
            Case(laplacian="consistent", kernel=kernel, h_over_dx=h_over_dx)
        _one_line(str(caught.value), "h_over_dx", "consistent")
    Case(laplacian="consistent", kernel=kernel, h_over_dx=reach * 1.01)
    Case(laplacian="brookshaw", kernel=kernel, h_over_dx=reach * 1.001)


@pytest.mark.parametrize("ghost", [True, False])
@pytest.mark.parametrize("kernel", sorted(KERNELS))
def test_planning_refuses_the_consistent_fits_the_run_would(kernel, ghost, monkeypatch):
    # Just above the reach the fit is ill conditioned for a while (each kernel for another while):
    # a case is refused when it is made exactly where building its operator would refuse it.
    from sphstudy.running.fixed_problem import build

    def verdict(make):
        try:
            make()
        except CaseError:
            return False
        return True

    reach = math.sqrt(2.0) / KERNELS[kernel].support_factor
    settings = [dict(n=11, laplacian="consistent", kernel=kernel, ghost=ghost, h_over_dx=reach + above)
                for above in (1e-6, 1e-5, 1e-4, 3e-4, 6e-4, 1e-3, 3e-3, 1e-2)]
    planned = [verdict(lambda: Case(**setting)) for setting in settings]
    monkeypatch.setattr(Case, "_check_consistent_reach", lambda self: None)  # the run's verdict alone
    ran = [verdict(lambda: build(Case(**setting))) for setting in settings]
    verdicts = list(zip(planned, ran))
    assert all(planned == ran for planned, ran in verdicts), verdicts
    assert {ran for _, ran in verdicts} == {False, True}  # both sides of the edge were tried


def test_empty_output_times_are_one_line():
    with pytest.raises(CaseError) as caught:
        Case(times=[])
    _one_line(str(caught.value), "times")


def test_a_name_too_long_for_a_file_is_refused_and_the_longest_allowed_is_written(tmp_path):
    times = [round(0.001 * k, 3) for k in range(1, 200)]
    for count in range(1, len(times)):
        try:
            case = Case(times=times[:count])
        except CaseError as error:
            _one_line(str(error), "times", str(MAX_NAME_BYTES))
            break
        longest = case
    else:
        pytest.fail("no name was too long")
    assert len(longest.name().encode()) <= MAX_NAME_BYTES
    host_name = "h" * 64  # the longest host name: the temporary suffix is cut to a bound
    import sphstudy.files.netcdf as io
    assert len(io._HOST) <= io.HOST_CHARS and len(host_name) > io.HOST_CHARS
    path = _record(longest, tmp_path / f"{longest.name()}.nc")
    assert case_from_name(path.stem) == longest


@pytest.mark.parametrize("name", ["plate_n11_h1.28_ghost1", "plate_n11_h1.28_ghost1.txt"])
def test_a_batch_refuses_a_name_that_is_not_a_case_file(tmp_path, capsys, name):
    out = tmp_path / name
    assert main(["batch", str(out)]) == 2
    _one_line(capsys.readouterr().err, ".nc")
    assert not out.exists()


# -- 5. tracebacks to one-line messages ------------------------------------------------------------

@pytest.mark.parametrize("content", ["", "a,b\n1,2\n", "\x00\x01garbage", ",".join(
    ["kind", "h_over_dx", "centre_error", "max_abs_error", "bracket_low", "bracket_high", "runs",
     "time", "xtol"]) + "\n"])
def test_figures_refuse_a_refined_csv_that_is_not_one(tmp_path, capsys, content):
    refined = tmp_path / "h_opt.csv"
    refined.write_text(content)
    assert main(["figures", str(tmp_path / "errors.nc"), "-o", str(tmp_path / "figs"),
                 "--refined", str(refined)]) == 2
    _one_line(capsys.readouterr().err, "--refined", "h_opt.csv")
    assert not (tmp_path / "figs").exists()


def _no_bracket_table(tmp_path):
    """A sealed study table over h/dx of failure records: no errors, so no bracket."""
    from sphstudy.study.table import write_table
    study = load_study({"name": "t", "grid": {"h_over_dx": [1.0, 1.2]},
                        "fixed": {**TINY, "times": [0.5]}})
    for case in study.cases:
        _record(case, tmp_path / "cases" / f"{case.name()}.nc")
    write_table(build_table(study, tmp_path / "cases"), tmp_path / "errors.nc")
    return tmp_path / "errors.nc"


@pytest.mark.parametrize("where", ["folder", "read-only folder", "under a file"])
def test_optimise_refuses_its_output_before_any_run(tmp_path, capsys, monkeypatch, where):
    import sphstudy.cli
    from sphstudy.study import refine_optimum
    table = _no_bracket_table(tmp_path)
    (tmp_path / "file.txt").write_text("x")
    output = {"folder": tmp_path, "read-only folder": tmp_path / "h_opt.csv",
              "under a file": tmp_path / "file.txt" / "h_opt.csv"}[where]
    if where == "read-only folder":  # os.access stands in for it (the tests may run as root)
        monkeypatch.setattr(sphstudy.cli.os, "access", lambda path, mode: False)

    def no_runs(*args, **kwargs):
        raise AssertionError("the runs started before the output was checked")

    monkeypatch.setattr(refine_optimum, "optimise", no_runs)
    assert main(["optimise", str(table), "-o", str(output)]) == 2
    _one_line(capsys.readouterr().err, f"-o {output}")


def test_optimise_without_a_bracket_says_so_and_fails(tmp_path, capsys):
    table = _no_bracket_table(tmp_path)
    out = tmp_path / "h_opt.csv"
    assert main(["optimise", str(table), "-o", str(out)]) == 1
    _one_line(capsys.readouterr().err, "no bracket")
    assert not out.exists()


@pytest.mark.parametrize("folder", ["{t}/missing", "{t}/file.txt", ""])
def test_clean_refuses_what_is_not_a_folder(tmp_path, capsys, folder):
    (tmp_path / "file.txt").write_text("x")
    assert main(["clean", folder.format(t=tmp_path)]) == 2
    _one_line(capsys.readouterr().err, "sphstudy clean: ", "folder")


@pytest.mark.parametrize("config, words", [
    ({"name": "t", "grid": {"n": "21"}}, ["grid/n", "'21'", "list"]),
    ({"name": "t", "grid": {"n": 21}}, ["grid/n", "21", "list"]),
    ({"name": "t", "grid": {"n": [21]}, "figures": "contours"}, ["figures", "'contours'", "list"]),
])
def test_a_config_value_that_is_not_a_list_is_named_whole(config, words):
    with pytest.raises(CaseError) as caught:
        load_study(config)
    _one_line(str(caught.value), *words)


def test_info_of_a_folder_says_so(tmp_path, capsys):
    assert main(["info", str(tmp_path)]) == 2
    _one_line(capsys.readouterr().err, str(tmp_path), "is a folder")


def test_a_flag_given_a_value_points_to_its_no_option(capsys):
    assert main(["run", "--ghost", "false"]) == 2
    _one_line(capsys.readouterr().err, "--ghost", "--no-ghost")


def test_version(capsys):
    import sphstudy
    assert main(["--version"]) == 0
    assert sphstudy.__version__ in capsys.readouterr().out


@pytest.mark.parametrize("scene", sorted(SCENES))
def test_info_shows_flags_as_words_and_only_the_parameters_the_case_uses(tmp_path, capsys, scene):
    case = Case(scene=scene, **{**TINY, **valid(scene)})
    path = _record(case, tmp_path / f"{case.name()}.nc")
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    import re
    shown = {m[1] for m in re.finditer(r"^  [* ] (\w+) = ", out, re.M)}
    assert shown == {name for name in PARAMETERS if case.uses(name)[0]}
    assert f"ghost = {str(case.ghost).lower()}" in out and "allow_unstable = false" in out
