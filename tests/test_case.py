"""Case validation names the bad parameter; canonical names map one case to one file."""
import pytest

from sphstudy import Case, CaseError
from sphstudy.common.parameters import canonical


@pytest.mark.parametrize("changes, parameter", [
    ({"n": 2}, "n"), ({"n": 4.5}, "n"), ({"n": True}, "n"),
    ({"h_over_dx": 0}, "h_over_dx"), ({"h_over_dx": -1.0}, "h_over_dx"), ({"h_over_dx": 9.0}, "h_over_dx"),
    ({"h_over_dx": "1.28"}, "h_over_dx"), ({"dt": 0.0}, "dt"), ({"dt": float("nan")}, "dt"),
    ({"dt": 0.0007}, "times"), ({"dt": 0.003, "times": (3.0,)}, "t_end"), ({"dt": "1e-3"}, "dt"),
    ({"jitter": 0.5}, "jitter"), ({"jitter": -0.1}, "jitter"), ({"seed": -1}, "seed"),
    ({"dt_fraction": 0.0}, "dt_fraction"), ({"allow_unstable": 2}, "allow_unstable"), ({"Ti": 0.0}, "Ti"), ({"times": (1.0005,)}, "times"), ({"times": (9.0,)}, "times"),
    ({"times": (-1.0,)}, "times"), ({"kernel": "gauss"}, "kernel"), ({"integrator": "rk5"}, "integrator"),
    ({"scene": "sphere"}, "scene"), ({"laplacian": "x"}, "laplacian"), ({"H": 3.3}, "H"),
    ({"L": 0.0}, "L"), ({"alpha": -1.0}, "alpha"), ({"ghost": "yes"}, "ghost"), ({"Ti": None}, "Ti"),
])
def test_bad_parameter_is_named(changes, parameter):
    with pytest.raises(CaseError, match=rf"^{parameter}\b"):
        Case(**changes)


def test_times_default_and_t_end_added():
    assert Case().times == (1.0, 4.0, 8.0)
    assert Case(t_end=30.0).times == (1.0, 4.0, 8.0, 30.0)
    assert Case(t_end=2.0).times == (1.0, 2.0)
    assert Case(times=(0.5,), t_end=2.0).times == (0.5, 2.0)
    assert Case(times=(8.0 - 1e-13,)).times[0] == pytest.approx(8.0)


def test_canonical_format():
    assert [canonical(v) for v in (1.28, 0.001, 10.0, 41, True, (1.0, 4.0))] == \
        ["1.28", "0.001", "10", "41", "1", "1-4"]
    assert canonical(1.2800000000000002) != canonical(1.28)


def test_names_are_canonical_and_distinct():
    assert Case().name() == "plate_n41_h1.28_ghost1"
    assert Case(n=81, h_over_dx=1.0, ghost=False).name() == "plate_n81_h1_ghost0"
    assert Case(integrator="rk4", dt=0.0005).name() == "plate_n41_h1.28_ghost1_integrator-rk4_dt0.0005"
    assert Case(t_end=30.0).name() == "plate_n41_h1.28_ghost1_t_end30"
    variants = [Case(), Case(h_over_dx=1.3), Case(ghost=False), Case(dt=0.0005), Case(H=5.0),
                Case(times=(2.0,)), Case(Tb=1.0), Case(alpha=2.0)]
    assert len({c.name() for c in variants}) == len(variants)
    assert Case(h_over_dx=1.28).name() == Case(h_over_dx=1.2800).name()


def test_case_is_immutable_and_replace_revalidates():
    case = Case()
    with pytest.raises(AttributeError):
        case.n = 5
    assert case.replace(n=21).n == 21
    with pytest.raises(CaseError):
        case.replace(n=1)
