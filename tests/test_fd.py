"""The five-point finite-difference reference: its known spectrum and its second-order convergence."""
import numpy as np
import pytest

from sphstudy import Case, CaseError, run_case
from sphstudy.methods import stability
from sphstudy.running.fixed_problem import build


def test_spectrum_is_the_five_point_formula():
    """lambda_kl = -(4 alpha / dx^2) (sin^2(k pi / 2m) + sin^2(l pi / 2m)), k, l = 1 .. m-1, m = n-1."""
    case = Case(method="fd", ghost=False, n=21, alpha=2.0)
    lat, ghosts, op, _ = build(case)
    m = case.n - 1
    s = np.sin(np.arange(1, m) * np.pi / (2 * m)) ** 2
    exact = -(4 * case.alpha / case.dx**2) * (s[:, None] + s[None, :])
    limits = stability.analyse(op, lat, case)
    assert limits["lambda_max"] == pytest.approx(-exact.min(), rel=1e-12)
    assert limits["lambda_slowest"] == pytest.approx(exact.max(), rel=1e-12)
    assert ghosts.count == 0 and op.neighbours.max() == 4


@pytest.mark.slow
def test_second_order_in_space():
    """At dt = a fixed fraction of the limit (dt ~ dx^2) the error falls by 4 per halving of dx."""
    errors = [float(run_case(Case(method="fd", ghost=False, n=n, dt="auto", t_end=4.0)).max_abs_error[-1])
              for n in (21, 41, 81)]
    assert errors[0] / errors[1] == pytest.approx(4, rel=0.1)
    assert errors[1] / errors[2] == pytest.approx(4, rel=0.1)


@pytest.mark.parametrize("changes, parameter", [
    ({"ghost": True}, "ghost"), ({"ghost": False, "h_over_dx": 1.5}, "h_over_dx"),
    ({"ghost": False, "jitter": 0.1}, "jitter"), ({"ghost": False, "method": "fem"}, "method"),
])
def test_sph_parameters_are_refused(changes, parameter):
    with pytest.raises(CaseError, match=rf"^{parameter}\b"):
        Case(**{"method": "fd", **changes})


def test_fd_names_omit_sph_axes():
    assert Case(method="fd", ghost=False).name() == "plate_n41_fd"
    assert Case(method="fd", ghost=False, n=81, dt=0.0005).name() == "plate_n81_fd_dt0.0005"
