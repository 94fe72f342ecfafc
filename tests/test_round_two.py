"""Issue 27 ("Nothing wrong accepted, round two"): planning that cannot hang, step counts that follow
each method's limit, refusals at planning, seals that cover what is read, one-line messages."""
import math
from pathlib import Path

import numpy as np
import pytest

from sphstudy import Case, CaseError
from sphstudy.cases import cost
from sphstudy.scenes import couette_exact as ce
from sphstudy.running.solver import solve


# -- 1. the wall term's work does not grow with the images that overlap ---------------------------

class _CountingExp:
    """A stand-in for a module (math or numpy) whose exp counts the values it is given and stops
    the caller (RuntimeError) past ``budget``; everything else is the module's."""

    def __init__(self, module, budget):
        self._module, self.count, self.budget = module, 0, budget

    def __getattr__(self, name):
        return getattr(self._module, name)

    def exp(self, value):
        self.count += np.size(value)
        if self.count > self.budget:
            raise RuntimeError(f"over {self.budget} exponentials")
        return self._module.exp(value)


def _exponentials(monkeypatch, args, budget):
    counters = _CountingExp(math, budget), _CountingExp(np, budget)
    monkeypatch.setattr(ce, "math", counters[0])
    monkeypatch.setattr(ce, "np", counters[1])
    ce.wall_term(*args)
    monkeypatch.undo()
    return counters[0].count + counters[1].count


# (t_end, gamma, alpha, sigma0, c0y from the lower wall, Lx, gap): issue 27's planning hangs.
HANGS = {"gamma_1e6": (0.5, 1e6, 1e-3, 1.0, 10.0, 20.0, 20.0),
         "sigma0_1e6": (0.5, 1.0, 1e-3, 1e6, 10.0, 20.0, 20.0),
         "gap_Lx_1e-6": (0.5, 1.0, 1e-3, 1.0, 0.5e-6, 1e-6, 1e-6),
         "strain_1e5": (1.0, 1e5, 1e-3, 1.0, 12.5, 20.0, 20.0)}


@pytest.mark.parametrize("args", HANGS.values(), ids=HANGS)
def test_wall_term_work_does_not_grow_with_the_overlapping_images(monkeypatch, args):
    # The same count of exponentials as at the scene's defaults (one image each side), where the
    # old sum over 2K + 1 images (K ~ 8.6 sqrt(Sxx) / Lx, 1e5 .. 3e7 here) at ~2,100 times hung.
    defaults = _exponentials(monkeypatch, (3.0, 1.0, 1e-3, 1.0, 12.5, 20.0, 20.0), 10**9)
    assert _exponentials(monkeypatch, args, 2 * defaults) <= 2 * defaults


@pytest.mark.parametrize("c", [1e-4, 0.01, 0.5, math.pi * (1 - 1e-12), math.pi, 4.0, 30.0, 800.0])
def test_theta_is_the_sum_over_every_integer(c):
    k = np.arange(-4000, 4001)
    brute = math.fsum(np.exp(-c * k * k))
    assert ce._theta(np.array([c]))[0] == pytest.approx(brute, rel=1e-14)


def test_determinant_is_that_of_the_covariance():
    t = np.linspace(0.0, 7.0, 15)
    for gamma, alpha, sigma0 in ((1.0, 1e-3, 1.0), (0.7, 0.05, 1.3), (3.0, 2.0, 0.4)):
        sxx, sxy, syy = ce.covariance(t, gamma, alpha, sigma0)
        np.testing.assert_allclose(ce.determinant(t, gamma, alpha, sigma0), sxx * syy - sxy**2,
                                   rtol=1e-12)
    # Without diffusion the shear keeps the area: det = sigma0^4 at any strain (the difference
    # Sxx Syy - Sxy^2 has lost every digit at strain 1e9).
    assert ce.determinant(1e3, 1e6, 0.0, 2.0) == 16.0


def test_wall_term_with_many_images_is_the_largest_wall_value():
    """A spot eight times as wide as the period (the theta sum's wide branch), against the
    temperature summed image by image on the walls, maximised over x and t by brute force."""
    p = {"gamma": 1.0, "alpha": 0.1, "sigma0": 8.0, "A": 1.0, "c0x": 1.0, "c0y": 20.0, "Lx": 4.0, "H": 40.0}
    w = ce.wall_term(3.0, p["gamma"], p["alpha"], p["sigma0"], p["c0y"], p["Lx"], p["H"])
    x = np.linspace(0.0, p["Lx"], 201)
    brute = max(np.max(ce.temperature(x, np.full_like(x, yw), t, **p))
                for t in np.linspace(0.0, 3.0, 61) for yw in (0.0, p["H"]))
    assert brute <= w * (1 + 1e-10)
    assert brute >= w * (1 - 2e-3)


def test_a_strain_of_5e5_is_planned():
    case = Case(scene="couette", n=21, gamma=1e6, t_end=0.5, dt="auto", integrator="rk4")
    assert case.gamma * case.t_end == 5e5
    with pytest.raises(CaseError, match=r"^c0y = 2\.5 cm: the Gaussian reaches the plates"):
        Case(scene="couette", n=21, sigma0=1e6, t_end=0.5, dt="auto", integrator="rk4")


# -- 2. the cost model's steps follow each method's own limit ------------------------------------

# Small cases whose dt = auto is bound by: the co-moving grid's diffusion at strain 10 (radius
# alpha (8 + 400 + 20) / dx^2, 53 times the five-point one), MUSCL's and WENO5's CFL limits, and the
# strain per step (Lagrangian SPH).
STEPPED = {
    "comoving": dict(method="fd", advection="comoving", integrator="ssp_rk3", n=61, gap=60.0, Lx=20.0,
                     alpha=1.0, t_end=10.0, times=(10.0,), c0y=0.0),
    "muscl": dict(method="fd", advection="muscl", ghost=False, integrator="ssp_rk3", alpha=1e-3,
                  t_end=3.0, times=(3.0,)),
    "weno5": dict(method="fd", advection="weno5", ghost=False, integrator="ssp_rk3", alpha=1e-3,
                  t_end=3.0, times=(3.0,)),
}
STEPPED_SLOW = {"sph": dict(integrator="rk4", n=21, alpha=1e-3, t_end=1.0, times=(1.0,))}  # 20 s


@pytest.mark.parametrize("changes", [*STEPPED.values(), *(pytest.param(c, marks=pytest.mark.slow)
                                                          for c in STEPPED_SLOW.values())],
                         ids=[*STEPPED, *STEPPED_SLOW])
def test_steps_estimate_is_the_run_s_step_count(changes):
    case = Case(scene="couette", dt="auto", **changes)
    estimate, how = cost.steps_estimate(case)
    steps = solve(case).attrs["n_steps"]
    # The run takes the largest step below the limit that divides the output times: the same
    # count rounded up.
    assert how == "about" and estimate <= steps <= math.ceil(estimate * (1 + 1e-9))


def test_the_co_moving_grid_over_1e8_steps_is_refused():
    with pytest.raises(CaseError, match=r"^dt = 'auto': about 3\.18e\+08 steps to t_end = 10\.0 s, over 1e\+08"):
        Case(scene="couette", method="fd", advection="comoving", integrator="ssp_rk3", gamma=1000.0,
             t_end=10.0, alpha=0.1, c0y=0.0, n=21, dt="auto")


# -- 3. refused at planning: a period shorter than three supports, a spot narrower than dx --------

def test_a_period_under_three_supports_is_refused_where_the_run_would_fail():
    from sphstudy.sph.kernels import KERNELS
    from sphstudy.motion.heat import ShearedRowsHeat
    from sphstudy.scenes.couette import channel_particles

    # n = 21: dx = 1 cm, h = 1.25 cm, support 2.5 cm, 3 supports 7.5 cm: Lx = 8 runs, Lx = 7 cannot.
    common = dict(scene="couette", n=21, h_over_dx=1.25, c0x=2.0, integrator="rk4", dt="auto",
                  t_end=0.1, times=(0.1,), alpha=0.01)
    assert 3 * KERNELS["cubic_spline"].support(1.25) == 7.5
    assert np.isfinite(solve(Case(Lx=8.0, **common)).data_vars["max_abs_error"][1]).all()
    with pytest.raises(CaseError, match=r"^Lx = 7\.0: the period Lx = 7\.0 cm is shorter than 3 kernel "
                                        r"supports, 3 x 2\.5 cm"):
        Case(Lx=7.0, **common)
    p = channel_particles(20.0, 7.0, 21, 1.0, 0.0)
    with pytest.raises(ValueError, match="3 x the support"):  # what the run met before
        ShearedRowsHeat(p.motion, p.nx, p.evolving, np.zeros(p.motion.x0.size), h=1.25)


def test_h_over_dx_3_5_at_the_default_period_is_refused_by_name():
    with pytest.raises(CaseError, match=r"^h_over_dx = 3\.5: the period Lx = 20\.0 cm is shorter than 3 "
                                        r"kernel supports, 3 x 7 cm") as refused:
        Case(scene="couette", n=21, h_over_dx=3.5, integrator="rk4", dt="auto", t_end=0.5, alpha=1e-4)
    assert refused.value.for_cli().startswith("--h-over-dx = 3.5:")
    Case(scene="couette", n=41, h_over_dx=3.5, integrator="rk4", dt="auto", t_end=0.5, alpha=1e-4)


def test_a_spot_narrower_than_dx_is_refused():
    common = dict(scene="couette", n=21, alpha=1e-4, t_end=0.5, integrator="rk4", dt="auto")
    with pytest.raises(CaseError, match=r"^sigma0 = 0\.01 cm: narrower than the particle spacing dx = "
                                        r"1\.0 cm.*100 % of its peak"):
        Case(sigma0=0.01, **common)
    Case(sigma0=1.0, **common)
    with pytest.raises(CaseError, match=r"^sigma0 = 0\.999999 cm"):
        Case(sigma0=0.999999, **common)


def test_at_sigma0_dx_the_lattice_holds_the_spot_s_heat():
    """The reason of the threshold: the lattice's sum of the sampled Gaussian is its integral
    2 pi sigma0^2 up to aliasing 4 exp(-2 pi^2 sigma0^2 / dx^2) (Poisson summation), 1e-8 at
    sigma0 = dx, and all of it (an unseen spot) at sigma0 = dx / 100."""
    from sphstudy.scenes import SCENES

    dx, L = 1.0, 40.0
    x, y = np.meshgrid(np.arange(0.0, L, dx), np.arange(0.0, L, dx))
    for sigma0, c0 in ((1.0, 20.37), (0.01, 20.5)):
        T = np.exp(-((x - c0) ** 2 + (y - c0) ** 2) / (2 * sigma0**2))
        held = T.sum() * dx * dx / (2 * np.pi * sigma0**2)
        if sigma0 == 1.0:
            assert abs(held - 1) < 4 * np.exp(-2 * np.pi**2)
        else:
            assert held < 1e-6
    assert SCENES["couette"].spacing(Case(scene="couette", n=21, alpha=1e-4, t_end=0.5,
                                          integrator="rk4", dt="auto")) == dx


# -- 4. the seal covers the dimensions; derived values are checked; info checks what table does ----

@pytest.fixture(scope="module")
def couette_file(tmp_path_factory):
    """A completed Couette case (the MUSCL grid: quick) under its own name, and its case."""
    from sphstudy import write_case

    case = Case(scene="couette", method="fd", ghost=False, advection="muscl", integrator="ssp_rk3",
                n=21, alpha=1e-3, t_end=0.5, times=(0.5,), dt="auto")
    path = tmp_path_factory.mktemp("sealed") / f"{case.name()}.nc"
    write_case(solve(case), path)
    return path, case


def _copy(source, folder, name=None):
    import shutil

    return Path(shutil.copy(source, folder / (name or source.name)))


def _with_dimensions_renamed(source, target, renamed):
    """A copy of the netCDF file ``source`` at ``target``, byte for byte the same variables and
    attributes (the seal too), its dimensions renamed ({old: new}) wherever they are named."""
    import netCDF4

    with netCDF4.Dataset(source) as src, netCDF4.Dataset(target, "w", format="NETCDF4") as dst:
        for name, dimension in src.dimensions.items():
            dst.createDimension(renamed.get(name, name), len(dimension))
        for name, variable in src.variables.items():
            variable.set_auto_maskandscale(False)
            attrs = {key: variable.getncattr(key) for key in variable.ncattrs()}
            copy = dst.createVariable(name, variable.dtype, tuple(renamed.get(d, d) for d in variable.dimensions),
                                      fill_value=attrs.pop("_FillValue", None))
            copy.set_auto_maskandscale(False)
            copy[...] = variable[...]
            copy.setncatts(attrs)
        dst.setncatts({key: src.getncattr(key) for key in src.ncattrs()})
    return target


def test_dimensions_swapped_break_the_seal(couette_file, tmp_path):
    import netCDF4

    from sphstudy.files.netcdf import CorruptFile, verify

    path = couette_file[0]
    swapped = _with_dimensions_renamed(path, tmp_path / path.name, {"x": "y", "y": "x"})
    same = _with_dimensions_renamed(path, tmp_path / "same.nc", {})
    verify(same)  # the copy itself keeps the seal
    with netCDF4.Dataset(swapped) as nc, netCDF4.Dataset(path) as original:
        assert nc["T"].dimensions == ("time", "x", "y") and original["T"].dimensions == ("time", "y", "x")
        for name in original.variables:  # the values as they were: only the names of the axes moved
            np.testing.assert_array_equal(nc[name][...], original[name][...])
    with pytest.raises(CorruptFile, match="does not match its checksum"):
        verify(swapped)


def test_a_file_sealed_without_its_dimensions_is_an_older_seal(couette_file, tmp_path):
    import netCDF4

    from sphstudy.files.netcdf import CHECKSUM, CorruptFile, content_digest, verify

    path = _copy(couette_file[0], tmp_path)
    with netCDF4.Dataset(path, "a") as nc:
        nc.setncattr(CHECKSUM, content_digest(nc, dimensions=False))
    with pytest.raises(CorruptFile, match=r"sealed by an older sphstudy \(sha256 covers its values, not "
                                          r"which dimension is which\); rerun what wrote it$"):
        verify(path)


def _resealed(path, **attrs):
    import netCDF4

    from sphstudy.files.netcdf import seal

    with netCDF4.Dataset(path, "a") as nc:
        nc.setncatts(attrs)
    seal(path)  # a forger who knows the seal
    return path


@pytest.mark.parametrize("name, value, given", [("peclet", 1e6, "1000"), ("dx", 0.5, "1"),
                                                 ("band_high", 99.0, "100")])
def test_a_derived_value_resealed_wrong_is_refused_by_table_and_info(couette_file, tmp_path, capsys,
                                                                     name, value, given):
    from sphstudy.cli import main
    from sphstudy.study.table import StudyFileError, read_runs

    path, case = couette_file
    assert float(read_runs([path])[name].iloc[0]) == pytest.approx(float(given))
    forged = _resealed(_copy(path, tmp_path), **{name: value})
    with pytest.raises(StudyFileError, match=rf"^{forged}: {name} = .* in the file, but its parameters "
                                             rf"give {given}; rerun its case$"):
        read_runs([forged])
    assert main(["info", str(forged)]) == 2
    err = capsys.readouterr().err.strip()
    assert f"{name} = " in err and "\n" not in err and "Traceback" not in err


def test_info_refuses_a_file_that_holds_another_case_than_its_name(couette_file, tmp_path, capsys):
    from sphstudy.cli import main
    from sphstudy.study.table import StudyFileError, read_runs

    path, case = couette_file
    other = case.replace(alpha=1e-2)
    moved = _copy(path, tmp_path, f"{other.name()}.nc")
    with pytest.raises(StudyFileError, match="holds another case than its file name says"):
        read_runs([moved])
    assert main(["info", str(moved)]) == 2
    captured = capsys.readouterr()
    assert "holds another case than its file name says" in captured.err
    assert main(["info", str(path)]) == 0


# -- 5. one-line messages, outputs checked before the work -----------------------------------------

@pytest.mark.parametrize("grids", [{"n": [21]}, [["n", 21]], [{"n": [21]}, 5]])
def test_malformed_grids_are_one_line(tmp_path, capsys, grids):
    import yaml

    from sphstudy.cli import main
    from sphstudy.study.configs import ConfigError, load_study

    config = {"name": "g", "fixed": {"t_end": 1.0}, "grids": grids}
    with pytest.raises(ConfigError, match=r"^grids = .*: must be a list of grids, each a mapping"):
        load_study(config)
    path = tmp_path / "g.yaml"
    path.write_text(yaml.safe_dump(config))
    assert main(["table", str(path), "-o", str(tmp_path / "errors.nc")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("sphstudy table: grids = ") and err.count("\n") == 1


def test_optimise_quoted_false_is_refused_not_read_as_true():
    from sphstudy.study.configs import ConfigError, load_study

    config = {"name": "o", "grid": {"h_over_dx": [1.1, 1.2]}, "fixed": {"n": 11, "t_end": 1.0}}
    assert load_study({**config, "optimise": False}).optimise is False
    assert load_study({**config, "optimise": True}).optimise is True
    with pytest.raises(ConfigError, match=r"^optimise = 'false': must be true or false, unquoted$"):
        load_study({**config, "optimise": "false"})


def test_an_output_the_system_refuses_is_named_before_the_work(tmp_path, capsys, monkeypatch):
    """/proc takes no file, though its permission bits let root write (os.access says yes)."""
    from sphstudy.study import refine_optimum
    from sphstudy.cli import main

    monkeypatch.setattr(refine_optimum, "optimise", lambda *a: pytest.fail("the work started"))
    assert main(["optimise", str(tmp_path / "missing.nc"), "-o", "/proc/h_opt.csv"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("sphstudy optimise: -o /proc/h_opt.csv: cannot write in /proc") and err.count("\n") == 1
    config = tmp_path / "c.yaml"
    config.write_text("name: c\ngrid: {h_over_dx: [1.1, 1.2]}\nfixed: {n: 11, t_end: 1.0}\n")
    assert main(["table", str(config), "--cases", str(tmp_path), "-o", str(tmp_path / "errors.nc"),
                 "--csv", "/proc/x/e.csv"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("sphstudy table: --csv /proc/x/e.csv: cannot write in /proc") and "errors.nc" not in err


def test_a_nested_write_that_fails_is_named_itself(tmp_path):
    from sphstudy.files.netcdf import atomic_path

    with pytest.raises(OSError) as caught:
        with atomic_path(tmp_path / "errors.nc") as outer:
            outer.write_text("table")
            with atomic_path("/proc/x/e.csv"):
                pass
    assert str(caught.value).startswith("cannot write /proc/x/e.csv:") and "errors.nc" not in str(caught.value)
    assert not list(tmp_path.iterdir())  # neither file, nor a temporary one


def test_optimise_keeps_its_work_when_the_write_fails(tmp_path, capsys, monkeypatch):
    import contextlib

    import pandas as pd

    from sphstudy.files import netcdf
    from sphstudy.study import refine_optimum, table
    from sphstudy.cli import CANNOT_WRITE, main

    @contextlib.contextmanager
    def full_disk(path):
        yield tmp_path / "tmp.csv"
        raise OSError(f"cannot write {path}: [Errno 28] No space left on device")

    monkeypatch.setattr(table, "load_table", lambda path: None)
    monkeypatch.setattr(refine_optimum, "optimise", lambda *a: pd.DataFrame({"h_opt": [1.2837]}))
    monkeypatch.setattr(netcdf, "atomic_path", full_disk)
    assert main(["optimise", str(tmp_path), "-o", str(tmp_path / "h_opt.csv")]) == CANNOT_WRITE
    out, err = capsys.readouterr()
    assert "1.2837" in out
    assert err.startswith("sphstudy optimise: cannot write ") and "printed above" in err and err.count("\n") == 1


def test_ctrl_c_while_the_command_starts_is_one_line(tmp_path):
    import subprocess
    import sys

    # Ctrl-C arrives while the package imports (about a second of numba, scipy): raised here when
    # the import reaches sphstudy.running.batch, deterministically.
    script = """
import runpy, sys
class CtrlC:
    def find_spec(self, name, path, target=None):
        if name == "sphstudy.running.batch":
            raise KeyboardInterrupt
sys.meta_path.insert(0, CtrlC())
sys.argv = ["sphstudy", "run", "--n", "11", "-o", sys.argv[1]]
runpy.run_module("sphstudy", run_name="__main__", alter_sys=True)
"""
    result = subprocess.run([sys.executable, "-c", script, str(tmp_path / "x.nc")], capture_output=True,
                            text=True)
    assert result.returncode == 130
    assert result.stderr == "sphstudy: interrupted while starting; nothing written\n"
    assert not (tmp_path / "x.nc").exists()


def test_a_missing_case_file_the_contours_need_is_named(tmp_path, capsys):
    from sphstudy import run_case, write_case
    from sphstudy.cli import main
    from sphstudy.study.configs import load_study
    from sphstudy.files.netcdf import CorruptFile, verify

    config = tmp_path / "tiny.yaml"
    config.write_text("name: tiny\ngrid: {h_over_dx: [1.1, 1.2], ghost: [true, false]}\n"
                      "fixed: {n: 11, t_end: 0.5, dt: 0.01, times: [0.5]}\n")
    cases = tmp_path / "rd" / "cases"
    for case in load_study(config).cases:
        write_case(run_case(case), cases / f"{case.name()}.nc")
    assert main(["table", str(config), "--cases", str(cases), "-o", str(tmp_path / "rd" / "errors.nc")]) == 0
    gone = sorted(cases.iterdir())[0]
    gone.unlink()
    capsys.readouterr()
    assert main(["figures", str(tmp_path / "rd"), "-o", str(tmp_path / "rd" / "figs"), "--only", "contours"]) == 2
    err = capsys.readouterr().err
    assert err == f"sphstudy figures: {gone}: no such file\n"
    with pytest.raises(CorruptFile, match=r": no such file$"):
        verify(gone)


# -- 6. BLAS on one thread, as numba's threads are pinned -----------------------------------------

def test_the_command_pins_blas_to_one_thread_before_numpy_loads_it():
    import os
    import subprocess
    import sys

    # Every OpenBLAS loaded (numpy's, scipy's), asked for its threads; the environment asks for 2.
    script = """
import ctypes
import sphstudy.cli, scipy.linalg
names = ("scipy_openblas_get_num_threads64_", "scipy_openblas_get_num_threads", "openblas_get_num_threads")
libraries = sorted({line.split()[-1] for line in open("/proc/self/maps") if "openblas" in line.lower()})
for path in libraries:
    library = ctypes.CDLL(path)
    print(next(getattr(library, name) for name in names if hasattr(library, name))())
"""
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "2"}
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, check=True)
    counts = result.stdout.split()
    assert counts and set(counts) == {"1"}


def test_a_figure_for_other_scenes_is_refused_at_planning():
    """A figure declares the scenes it is drawn for: the plate's timing on a Couette study, or the
    Peclet figure on a plate study, stop the planning with one line naming the figure."""
    from sphstudy.study.configs import ConfigError, load_study

    couette = {"name": "x", "grid": {"n": [21]}, "fixed": {"scene": "couette", "alpha": 0.001, "t_end": 1.0}}
    for config, figure in ((couette, "lattice_factor"), ({"name": "y", "grid": {"n": [11]}}, "error_vs_peclet")):
        with pytest.raises(ConfigError, match=figure):
            load_study({**config, "figures": [figure]})
    assert load_study({**couette, "figures": ["error_vs_peclet"]}).figures == ("error_vs_peclet",)
