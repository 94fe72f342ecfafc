"""Kernel properties that fail when a formula or its normalisation is wrong."""
import numpy as np
import pytest
from scipy.integrate import quad

from sphstudy.sph.compiled_kernels import kernel_arrays
from sphstudy.sph.kernels import KERNEL_FLAGS, KERNELS, SUPPORT_FACTORS, flag_of

KERNEL_NAMES = sorted(KERNELS)
H = 0.7  # cm, any positive value


@pytest.mark.parametrize("name", KERNEL_NAMES)
def test_zeroth_moment_is_one(name):
    k = KERNELS[name]
    total, _ = quad(lambda r: 2 * np.pi * r * k.value(r, H), 0, k.support(H), points=[H, 2 * H])
    assert total == pytest.approx(1.0, rel=1e-10)


@pytest.mark.parametrize("name", KERNEL_NAMES)
def test_first_moment_vanishes_off_lattice(name):
    """sum_j V W(x0 - x_j) (x_j - x0) = 0 on a fine lattice around an off-lattice point."""
    k = KERNELS[name]
    spacing = H / 40
    g = np.arange(-200, 201) * spacing
    X, Y = np.meshgrid(g, g)
    x0, y0 = 0.3 * spacing, 0.71 * spacing
    w = k.value(np.hypot(X - x0, Y - y0), H) * spacing**2
    assert w.sum() == pytest.approx(1.0, rel=1e-4)
    assert abs((w * (X - x0)).sum()) < 1e-9 * H and abs((w * (Y - y0)).sum()) < 1e-9 * H


@pytest.mark.parametrize("name", KERNEL_NAMES)
def test_compact_support_and_derivative(name):
    k = KERNELS[name]
    r = np.linspace(0, 4 * H, 4001)
    outside = r >= k.support(H)
    assert np.all(k.value(r[outside], H) == 0) and np.all(k.dwdr(r[outside], H) == 0)
    assert np.all(k.value(r[~outside], H) > 0)
    inner = r[(r > 1e-3) & (r < k.support(H) - 1e-3)]
    step = 1e-6
    numeric = (k.value(inner + step, H) - k.value(inner - step, H)) / (2 * step)
    np.testing.assert_allclose(k.dwdr(inner, H), numeric, rtol=1e-6, atol=1e-8)
    assert k.dwdr(0.0, H) == 0.0
    assert np.all(np.diff(k.value(r[~outside], H)) < 0)  # falls monotonically to the support


@pytest.mark.parametrize("name, second", [
    # int x^2 W dA = pi h^4 a int_0^s R^3 f(R) dR, the polynomials integrated exactly (fractions):
    ("cubic_spline", 31 / 98), ("wendland_c2", 5 / 18), ("quintic_spline", 2771 / 5736),
])
def test_second_moment_matches_hand_integral(name, second):
    k = KERNELS[name]
    value, _ = quad(lambda r: np.pi * r**3 * k.value(r, H), 0, k.support(H), points=[H, 2 * H])
    assert value == pytest.approx(second * H**2, rel=1e-10)


def test_the_compiled_loops_flags_are_the_registrys():
    assert list(KERNEL_FLAGS) == list(KERNELS) and sorted(KERNEL_FLAGS.values()) == list(range(len(KERNELS)))
    for name, kernel in KERNELS.items():
        assert flag_of(name) == KERNEL_FLAGS[name]
        assert SUPPORT_FACTORS[KERNEL_FLAGS[name]] == kernel.support_factor
        # the flag's compiled kernel is this kernel (zeroth moment 1, support where the registry says)
        r = np.linspace(0.0, 1.5 * kernel.support(H), 3001)
        w, dw = kernel_arrays(KERNEL_FLAGS[name], r, H)
        np.testing.assert_allclose(w, kernel.value(r, H), rtol=1e-12, atol=1e-14 * kernel.value(0.0, H))
        np.testing.assert_allclose(dw, kernel.dwdr(r, H), rtol=1e-12, atol=1e-14 * np.abs(dw).max())


@pytest.mark.parametrize("name", ["gaussian", "Cubic_Spline", ""])
def test_an_unknown_kernel_name_is_refused(name):
    with pytest.raises(ValueError, match="unknown kernel"):
        flag_of(name)
