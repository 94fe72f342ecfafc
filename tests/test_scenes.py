"""The scene registry: each scene's walls, what it builds, and the convergence of its methods
against its exact solution (issue 14: the convective plate and the disk)."""
import re
from pathlib import Path

import numpy as np
import pytest

from sphstudy import Case, CaseError, solve
from sphstudy.sph.particles import convective, insulated, lattice, wall_images
from sphstudy.scenes import SCENE_PARAMETERS, SCENES

SOURCE = Path(__file__).resolve().parents[1] / "src" / "sphstudy"


def final_errors(**changes):
    """(centre error, max |error|) at t = 8 s, percent of Ti."""
    data = solve(Case(times=(8.0,), **changes)).data_vars
    return abs(float(data["centre_error"][1][-1])), float(data["max_abs_error"][1][-1])


@pytest.mark.parametrize("d", [0.05, 0.25, 1.0, 3.0])
def test_convective_image_makes_the_robin_condition_hold_at_the_wall(d):
    """With the wall value the pair's mean and the normal derivative its difference over 2 d,
    -k dT/dn = hc (T - T_inf) holds exactly for the image of any value T_j."""
    k, hc, T_inf = 1.3, 0.4, 7.0
    sign, offset = convective(k, hc, T_inf).image(np.array([d]))
    for T_j in (-20.0, 0.0, 55.5):
        T_g = offset[0] + sign[0] * T_j
        assert -k * (T_g - T_j) / (2 * d) == pytest.approx(hc * ((T_g + T_j) / 2 - T_inf), rel=1e-13)
    sign, offset = insulated().image(np.array([d]))
    assert (sign[0], offset[0]) == (1.0, 0.0)


def test_corner_image_applies_both_walls_rules():
    """The image across x = L and y = H of a particle near that corner equals the x-wall's rule
    applied to its y-wall image's value."""
    lat = lattice(4.0, 4.0, 5)
    robin = convective(1.0, 0.5, 10.0)
    ghosts = wall_images(lat, 2.5, [insulated(), robin, insulated(), robin])
    T = np.linspace(-3.0, 40.0, lat.x.size)
    value = ghosts.offset + ghosts.sign * T[ghosts.source]
    corner = np.flatnonzero((ghosts.x > 4.0) & (ghosts.y > 4.0))
    assert corner.size == 4  # the 2 x 2 particles within reach of both walls, not on them
    for g in corner:
        s = ghosts.source[g]
        dx, dy = 4.0 - lat.x[s], 4.0 - lat.y[s]
        (sign_y,), (offset_y,) = robin.image(np.array([dy]))
        (sign_x,), (offset_x,) = robin.image(np.array([dx]))
        assert value[g] == pytest.approx(offset_x + sign_x * (offset_y + sign_y * T[s]), rel=1e-14)
        assert (ghosts.x[g], ghosts.y[g]) == (8.0 - lat.x[s], 8.0 - lat.y[s])


def test_a_scene_builds_only_what_its_walls_need():
    """The plate's FD holds its walls and needs no image; the convective plate holds no particle,
    and its FD images only the row next to each wall (the ghost-node rule's outer neighbour)."""
    plate = SCENES["plate"].fd(Case(method="fd", ghost=False, n=11))
    assert plate[1].count == 0 and plate[0].held.sum() == 40
    case = Case(scene="convective_plate", method="fd", ghost=False, n=11)
    lat, ghosts, _ = SCENES["convective_plate"].fd(case)
    assert not lat.held.any() and lat.interior.size == 121
    assert ghosts.count == 4 * 11 and np.all(np.isin(np.round(ghosts.x, 12), [-1.0, 11.0])
                                             | np.isin(np.round(ghosts.y, 12), [-1.0, 11.0]))


def test_without_images_the_convective_plate_keeps_its_heat():
    """Without ghosts nothing imposes the convective walls: Brookshaw's pair sum is conservative,
    so the mean temperature stays Ti (to round-off) while the exact plate cools."""
    data = solve(Case(scene="convective_plate", ghost=False, n=21, dt=0.01, times=(8.0,)))
    T = data.data_vars["T"][1][-1]
    assert T.mean() == pytest.approx(100.0, rel=1e-12)
    assert data.data_vars["T_exact"][1][-1].mean() < 90.0


@pytest.mark.parametrize("changes", [
    {"scene": "convective_plate", "method": "fd", "ghost": False, "dt": "auto"},
    {"scene": "convective_plate", "laplacian": "consistent", "dt": "auto"},
    {"scene": "disk", "method": "fd", "ghost": False, "integrator": "crank_nicolson", "dt": 0.01},
    {"scene": "disk", "laplacian": "consistent", "ghost": False, "dt": "auto"},
], ids=["convective-fd", "convective-consistent", "disk-fd", "disk-consistent"])
@pytest.mark.parametrize("ns", [(11, 21, 41), pytest.param((21, 41, 81), marks=pytest.mark.slow)],
                         ids=["n11-41", "n21-81"])
def test_second_order_methods_converge_at_second_order(changes, ns):
    """Max |error| at t = 8 s falls by about 4 per halving of dx (n = 11, 21, 41; and, slow, 21,
    41, 81): the walls' rules (Robin images, Shortley-Weller, wall particles on the circle) keep
    the order of the interior."""
    errors = [final_errors(n=n, **changes)[1] for n in ns]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((orders > 1.8) & (orders < 2.3)), orders


def test_brookshaw_on_the_convective_plate_stops_at_its_lattice_floor():
    """Brookshaw with images does not converge at fixed h/dx: its error is the lattice factor's
    (docs/method.md), so doubling n changes it by less than a factor 1.5."""
    coarse, fine = (final_errors(scene="convective_plate", n=n, dt="auto")[1] for n in (41, 81))
    assert 1 / 1.5 < fine / coarse < 1.5


@pytest.mark.parametrize("changes, parameter, scene", [
    ({"hc": 0.2}, "hc", "convective_plate"), ({"R": 2.0}, "R", "disk"),
    ({"scene": "disk", "L": 5.0}, "L", "plate"), ({"scene": "convective_plate", "Tb": 3.0}, "Tb", "plate"),
])
def test_a_scene_parameter_is_refused_on_other_scenes(changes, parameter, scene):
    with pytest.raises(CaseError, match=rf"^{parameter} = .*only used with .*scene: {scene}"):
        Case(**changes)


@pytest.mark.parametrize("changes, parameter", [
    ({"scene": "disk", "jitter": 0.4}, "jitter"), ({"scene": "disk", "n": 5, "h_over_dx": 2.0,
                                                     "kernel": "quintic_spline"}, "h_over_dx"),
    ({"scene": "convective_plate", "hc": 1e-6, "k": 1e6}, "hc"),
    ({"scene": "convective_plate", "ghost": False, "laplacian": "consistent"}, "ghost"),
])
def test_a_scene_checks_its_own_geometry(changes, parameter):
    with pytest.raises(CaseError, match=rf"^{parameter} = "):
        Case(**changes)


def test_nothing_outside_a_scene_entry_names_it():
    """A new scene is one module under scenes/ and one entry in SCENES: no module outside scenes/
    quotes a scene's name, nor reads a scene-specific parameter (they reach the code through the
    scene's methods)."""
    others = [path for path in SOURCE.rglob("*.py") if "scenes" not in path.relative_to(SOURCE).parts]
    for path in others:
        text = path.read_text()
        for name in SCENES:
            assert not re.search(rf"[\"']{name}[\"']", text), (path.name, name)
        if path.name != "case.py":  # where the parameters are declared
            for parameter in SCENE_PARAMETERS:
                assert not re.search(rf"\bcase\.{parameter}\b", text), (path.name, parameter)


def test_an_operator_with_a_mode_that_does_not_decay_is_refused(monkeypatch):
    """An explicit limit of 0 (an eigenvalue with real part >= 0) refuses the case with a failure
    record saying why, under a given dt and under dt = auto alike, instead of dividing by it."""
    from sphstudy.methods import stability
    from sphstudy.running.solver import RunFailure

    analyse = stability.analyse

    def growing(op, lat, case):
        return {**analyse(op, lat, case), "dt_limit": 0.0, "lambda_slowest": 1e-12}

    monkeypatch.setattr(stability, "analyse", growing)
    for dt in (0.01, "auto"):
        with pytest.raises(RunFailure, match="mode that does not decay") as failure:
            solve(Case(n=11, dt=dt, t_end=0.1, times=(0.1,)))
        assert failure.value.record.attrs["status"] == "refused"
