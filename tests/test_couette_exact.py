"""The Couette exact solution (sphstudy.scenes.couette_exact): PDE residual, conservation, images, walls."""
import numpy as np
import pytest

from sphstudy.scenes import couette_exact as ce

# The scene's defaults (Case's couette parameters) at the study's alpha and t_end.
DEF = {"gamma": 1.0, "alpha": 1e-3, "sigma0": 1.0, "A": 1.0, "c0x": 10.0, "c0y": 12.5, "Lx": 20.0,
       "H": 20.0, "t_end": 3.0}
PARAMS = {k: DEF[k] for k in ("gamma", "alpha", "sigma0", "A", "c0x", "c0y", "Lx", "H")}
# A second scene where diffusion is not small next to advection (Pe = 0.7 * 1.69 / 0.05 ~ 24).
STRONG = {**PARAMS, "gamma": 0.7, "alpha": 0.05, "sigma0": 1.3, "A": 2.5, "c0x": 3.0, "c0y": 8.0}

# Eighth-order central differences: first and second derivative weights for offsets -4..4.
D1 = np.array([1 / 280, -4 / 105, 1 / 5, -4 / 5, 0.0, 4 / 5, -1 / 5, 4 / 105, -1 / 280])
D2 = np.array([-1 / 560, 8 / 315, -1 / 5, 8 / 5, -205 / 72, 8 / 5, -1 / 5, 8 / 315, -1 / 560])
OFF = np.arange(-4, 5)


def _points(p, t, n, rng, spread=3.0):
    """n points around the blob at time t (within ~spread standard deviations), x wrapped."""
    sxx, sxy, syy = ce.covariance(t, p["gamma"], p["alpha"], p["sigma0"])
    cx, cy = ce.centre(t, p["gamma"], p["c0x"], p["c0y"], p["H"])
    L = np.linalg.cholesky(np.array([[sxx, sxy], [sxy, syy]]))
    z = rng.uniform(-spread, spread, size=(2, n))
    d = L @ z
    return np.mod(cx + d[0], p["Lx"]), cy + d[1]


def _residual(p, x, y, t, hx=0.02, ht=0.005, **kw):
    """T_t + u T_x - alpha (T_xx + T_yy) by eighth-order differences of ce.temperature, and the
    sizes of the advective and diffusive terms."""
    T = lambda xx, yy, tt: ce.temperature(xx, yy, tt, **p, **kw)  # noqa: E731
    Tt = sum(w * T(x, y, t + o * ht) for w, o in zip(D1, OFF) if w) / ht
    Tx = sum(w * T(x + o * hx, y, t) for w, o in zip(D1, OFF) if w) / hx
    Txx = sum(w * T(x + o * hx, y, t) for w, o in zip(D2, OFF)) / hx**2
    Tyy = sum(w * T(x, y + o * hx, t) for w, o in zip(D2, OFF)) / hx**2
    u = p["gamma"] * (y - p["H"] / 2)
    diff = p["alpha"] * (Txx + Tyy)
    return Tt + u * Tx - diff, np.max(np.abs(u * Tx)), np.max(np.abs(diff))


def _residual_ratio(p, times, **kw):
    """max |residual| / max |alpha Laplacian T| over points around the blob at the given times."""
    rng = np.random.default_rng(7)
    worst = 0.0
    for t in times:
        x, y = _points(p, t, 300, rng)
        res, adv, diff = _residual(p, x, y, t, **kw)
        assert diff > 0 and adv > 0
        worst = max(worst, np.max(np.abs(res)) / diff)
    return worst


TIMES = (0.1, 0.7, 1.5, 3.0, 4.5)


@pytest.mark.parametrize("p", [PARAMS, STRONG], ids=["defaults", "strong_diffusion"])
def test_pde_residual_small_next_to_the_diffusion_term(p):
    # The diffusive term is the smallest (1e-3 of the advective one at the defaults), so the
    # residual is measured against it: the diffusion coefficients in S are checked too.
    assert _residual_ratio(p, TIMES) < 1e-5


def _wrong_drop(t, gamma, alpha, sigma0):
    sxx, sxy, syy = _right(t, gamma, alpha, sigma0)
    return sxx, sxy - alpha * gamma * np.asarray(t) ** 2, syy


def _wrong_sign(t, gamma, alpha, sigma0):
    sxx, sxy, syy = _right(t, gamma, alpha, sigma0)
    return sxx, -sxy, syy


def _wrong_sxx(t, gamma, alpha, sigma0):
    sxx, sxy, syy = _right(t, gamma, alpha, sigma0)
    return sxx - 2 * alpha * gamma**2 * np.asarray(t) ** 3 / 3, sxy, syy


_right = ce.covariance


@pytest.mark.parametrize("p", [PARAMS, STRONG], ids=["defaults", "strong_diffusion"])
@pytest.mark.parametrize("wrong", [_wrong_drop, _wrong_sign, _wrong_sxx],
                         ids=["drop_alpha_gamma_t2", "flip_Sxy", "drop_Sxx_t3"])
def test_pde_residual_control_wrong_covariance_fails(p, wrong, monkeypatch):
    monkeypatch.setattr(ce, "covariance", wrong)
    assert _residual_ratio(p, TIMES) > 1e-2


def test_pde_residual_control_missing_images_fails():
    # At strain 3 the blob reaches across x = cx +- Lx/2; without images T jumps there.
    t = 3.0
    cx, cy = ce.centre(t, PARAMS["gamma"], PARAMS["c0x"], PARAMS["c0y"], PARAMS["H"])
    y = cy + np.linspace(-4.0, 4.0, 41)
    x = np.full_like(y, cx + PARAMS["Lx"] / 2 + 0.01)
    res, _, diff = _residual(PARAMS, x, y, t)
    assert np.max(np.abs(res)) / diff < 1e-5
    res0, _, diff0 = _residual(PARAMS, x, y, t, n_images=0)
    assert np.max(np.abs(res0)) / diff0 > 1e-2


def test_initial_condition_is_the_gaussian_with_its_images():
    p = {**PARAMS, "c0x": 1.0}  # near x = 0, so the image at x + Lx matters on [0, Lx)
    x, y = np.meshgrid(np.linspace(0, p["Lx"], 201), np.linspace(0, p["H"], 101))
    expected = sum(np.exp(-((x - p["c0x"] + k * p["Lx"]) ** 2 + (y - p["c0y"]) ** 2)
                          / (2 * p["sigma0"] ** 2)) for k in range(-3, 4)) * p["A"]
    got = ce.temperature(x, y, 0.0, **p)
    np.testing.assert_allclose(got, expected, rtol=1e-13, atol=1e-300)
    assert np.max(np.abs(got - expected) / p["A"]) < 1e-15
    # x = Lx, y = c0y: only the image at c0x + Lx (1 cm away) is there
    edge = ce.temperature(p["Lx"], p["c0y"], 0.0, **p)
    assert edge == pytest.approx(p["A"] * np.exp(-0.5 / p["sigma0"] ** 2), rel=1e-14)


@pytest.mark.parametrize("p, t", [(PARAMS, 0.0), (PARAMS, 1.0), (PARAMS, 3.0), (STRONG, 3.0),
                                  (STRONG, 8.0)])
def test_integral_over_one_period_is_conserved(p, t):
    # Rectangle rule: spectrally accurate for the periodic x and the Gaussian decay in y.
    sxx, sxy, syy = ce.covariance(t, p["gamma"], p["alpha"], p["sigma0"])
    cy = p["c0y"]
    h = 0.05
    x = np.arange(0.0, p["Lx"], h)
    y = np.arange(cy - 40 * np.sqrt(syy), cy + 40 * np.sqrt(syy), h)
    X, Y = np.meshgrid(x, y)
    total = ce.temperature(X, Y, t, **p).sum() * h * h
    exact = p["A"] * 2 * np.pi * p["sigma0"] ** 2
    assert abs(total / exact - 1) < 1e-12


@pytest.mark.parametrize("t", [0.0, 1.3, 3.0, 7.0])
def test_periodic_in_x(t):
    rng = np.random.default_rng(3)
    x = rng.uniform(0, PARAMS["Lx"], 500)
    y = rng.uniform(0, PARAMS["H"], 500)
    T0 = ce.temperature(x, y, t, **PARAMS)
    for shift in (1, -1, 3, -4):
        T1 = ce.temperature(x + shift * PARAMS["Lx"], y, t, **PARAMS)
        np.testing.assert_allclose(T1, T0, rtol=0, atol=1e-12 * PARAMS["A"])
    assert np.max(T0) > 1e-3  # the points do see the blob


@pytest.mark.parametrize("t", [0.0, 0.5, 2.0, 5.0])
def test_no_shear_is_the_isotropic_diffusing_gaussian(t):
    p = {**PARAMS, "gamma": 0.0, "alpha": 0.5, "c0x": 2.0}
    s2 = p["sigma0"] ** 2 + 2 * p["alpha"] * t
    x, y = np.meshgrid(np.linspace(0, p["Lx"], 161), np.linspace(0, p["H"], 81))
    expected = p["A"] * p["sigma0"] ** 2 / s2 * sum(
        np.exp(-((x - p["c0x"] + k * p["Lx"]) ** 2 + (y - p["c0y"]) ** 2) / (2 * s2))
        for k in range(-6, 7))
    np.testing.assert_allclose(ce.temperature(x, y, t, **p), expected, rtol=1e-13, atol=1e-300)
    sxx, sxy, syy = ce.covariance(t, 0.0, p["alpha"], p["sigma0"])
    assert sxx == pytest.approx(s2) and syy == pytest.approx(s2) and sxy == 0
    cx, cy = ce.centre(t, 0.0, p["c0x"], p["c0y"], p["H"])
    assert cx == p["c0x"] and cy == p["c0y"]


def test_centre_moves_with_the_flow_at_its_height():
    t = np.array([0.0, 1.0, 3.0])
    cx, cy = ce.centre(t, 1.0, 10.0, 12.5, 20.0)
    np.testing.assert_allclose(cx, 10.0 + 2.5 * t)  # unwrapped
    np.testing.assert_allclose(cy, 12.5)


def test_image_overlap_at_strain_3_is_about_7e_3():
    # The sheared blob's x-extent is sqrt(Sxx) ~ sqrt(1 + 3^2) ~ 3.2 cm; on the line midway
    # between two images (x = cx + Lx/2) the neighbour's tail reaches
    # amp exp(-(Lx/2)^2 / (2 Sxx)) ~ exp(-5) ~ 6.7e-3 A (at y = cy -+ 3 cm, along the tilt).
    t = 3.0
    p = PARAMS
    sxx, sxy, syy = ce.covariance(t, p["gamma"], p["alpha"], p["sigma0"])
    amp = p["sigma0"] ** 2 / np.sqrt(sxx * syy - sxy**2)
    formula = amp * np.exp(-(p["Lx"] / 2) ** 2 / (2 * sxx))
    assert 3.5e-3 < formula < 1.4e-2
    cx, cy = ce.centre(t, p["gamma"], p["c0x"], p["c0y"], p["H"])
    y = np.linspace(0.0, p["H"], 20001)
    x = np.full_like(y, cx + p["Lx"] / 2 - 1e-9)  # just inside the k = 0 Gaussian's half
    gap = ce.temperature(x, y, t, **p) - ce.temperature(x, y, t, n_images=0, **p)
    assert np.max(gap) / p["A"] == pytest.approx(formula, rel=1e-6)
    # On the horizontal line through the centre the neighbours are negligible (width there is
    # sqrt(det S / Syy) ~ 1 cm, not sqrt(Sxx)).
    on_line = ce.temperature(cx, cy, t, **p) - ce.temperature(cx, cy, t, n_images=0, **p)
    assert abs(on_line) < 1e-16


@pytest.mark.parametrize("p, t", [(PARAMS, 3.0), (PARAMS, 30.0), (STRONG, 20.0),
                                  ({**PARAMS, "alpha": 1.0}, 10.0)])
def test_image_count_leaves_less_than_1e_16(p, t):
    K = ce.image_count(t, p["gamma"], p["alpha"], p["sigma0"], p["Lx"])
    rng = np.random.default_rng(11)
    x = rng.uniform(0, p["Lx"], 2000)
    y = rng.uniform(-p["H"], 2 * p["H"], 2000)
    T = ce.temperature(x, y, t, **p)
    more = ce.temperature(x, y, t, n_images=K + 6, **p)
    assert np.all(np.abs(more - T) <= 1e-16 * p["A"] + 8 * np.finfo(float).eps * np.abs(more))
    assert ce.image_count(t, p["gamma"], p["alpha"], p["sigma0"], p["Lx"], tol=1e-30) > K


def _brute_wall(p, t_end, nt=301, nx=4001):
    best = 0.0
    x = np.linspace(0, p["Lx"], nx)
    for t in np.linspace(0, t_end, nt):
        for yw in (0.0, p["H"]):
            best = max(best, np.max(ce.temperature(x, np.full_like(x, yw), t, **p)) / p["A"])
    return best


@pytest.mark.parametrize("p, t_end", [
    (PARAMS, 3.0),
    ({**PARAMS, "alpha": 0.1}, 3.0),
    ({**PARAMS, "alpha": 1.0}, 3.0),
    ({**PARAMS, "gamma": 0.0, "alpha": 5.0}, 8.0),  # wall value peaks inside (0, t_end)
])
def test_wall_term_is_the_largest_wall_value(p, t_end):
    w = ce.wall_term(t_end, p["gamma"], p["alpha"], p["sigma0"], p["c0y"], p["Lx"], p["H"])
    brute = _brute_wall(p, t_end)
    assert brute <= w * (1 + 1e-10)
    assert brute >= w * (1 - 2e-3)


def test_wall_term_not_monotone_without_shear():
    p = {**PARAMS, "gamma": 0.0, "alpha": 5.0}
    args = (p["gamma"], p["alpha"], p["sigma0"], p["c0y"], p["Lx"], p["H"])
    # Syy = dy^2 / 2 at t = (7.5^2 / 2 - 1) / 10 ~ 2.7 s: the maximum so far stays after that.
    w3, w8 = ce.wall_term(3.0, *args), ce.wall_term(8.0, *args)
    assert w8 == pytest.approx(w3, rel=1e-3)
    assert ce._wall_value(8.0, *args) < 0.9 * w8


def test_the_scene_refuses_a_spot_whose_wall_term_exceeds_its_tolerance():
    """The scene's check is the wall term against WALL_TOLERANCE: the defaults pass (the initial
    Gaussian alone is 6.1e-13 on y = H), a spot moved to 1 cm from a plate does not."""
    from sphstudy import Case, CaseError
    from sphstudy.scenes.couette import WALL_TOLERANCE

    args = dict(gamma=PARAMS["gamma"], sigma0=PARAMS["sigma0"], c0y=PARAMS["c0y"], Lx=PARAMS["Lx"], H=PARAMS["H"])
    assert 1e-13 < ce.wall_term(DEF["t_end"], alpha=PARAMS["alpha"], **args) < WALL_TOLERANCE
    Case(scene="couette", alpha=PARAMS["alpha"], t_end=DEF["t_end"])
    with pytest.raises(CaseError, match=r"^c0y = 9\.0 cm: the Gaussian reaches the plates"):
        Case(scene="couette", alpha=PARAMS["alpha"], t_end=DEF["t_end"], c0y=9.0)


def test_peclet():
    assert ce.peclet(1.0, 1.0, 1e-3) == pytest.approx(1e3)
    assert ce.peclet(2.0, 3.0, 0.5) == pytest.approx(36.0)
    assert ce.peclet(0.0, 1.0, 1e-3) == 0.0
