"""The smoothing kernels of ``kernels.KERNELS`` compiled, by their integer flag (``KERNEL_FLAGS``),
for the loops of moving particles: ``kernel_w`` / ``kernel_dwdr`` per pair (``shape_of``,
``slope_of`` inside the loops), the same f(R) and f'(R) in truncated powers (s)_+ = max(s, 0),
branch-free, products only. The two evaluations agree to a few ulp (tests/test_kernels.py) but
not to the bit: numpy's ``**`` on arrays is a vectorised pow (SVML on AVX-512) whose last bit
sometimes differs from a product's and from libm's pow (which numba calls), so neither form can be
computed from the other with both the fixed and the moving cases' results kept bit for bit.
"""
import math

import numpy as np
from numba import njit

from ..common import jit_cache  # noqa: F401  (first: sets numba's cache folder before any @njit)
from .kernels import KERNEL_FLAGS, SUPPORT_FACTORS

_CUBIC, _WENDLAND = KERNEL_FLAGS["cubic_spline"], KERNEL_FLAGS["wendland_c2"]  # the quintic: any other flag


# Branch-free: the pair loops evaluate them on every listed pair, and a branch on r < support
# mispredicts on about half of a skinned neighbour list's pairs. Beyond the support every term is an exact
# 0.0, so such pairs add exactly nothing.
@njit(cache=True, inline="always")
def shape_of(flag, R):
    """f(R) of kernel ``flag`` (``Kernel.shape``): W = norm(h) f(r / h)."""
    if flag == _CUBIC:  # [(2 - R)_+^3 - 4 (1 - R)_+^3] / 6
        a = max(2.0 - R, 0.0)
        b = max(1.0 - R, 0.0)
        return (a * a * a - 4.0 * b * b * b) / 6.0
    if flag == _WENDLAND:  # (1 - R/2)_+^4 (2 R + 1)
        a = max(1.0 - 0.5 * R, 0.0)
        a2 = a * a
        return a2 * a2 * (2.0 * R + 1.0)
    a = max(3.0 - R, 0.0)  # quintic: (3 - R)_+^5 - 6 (2 - R)_+^5 + 15 (1 - R)_+^5
    b = max(2.0 - R, 0.0)
    c = max(1.0 - R, 0.0)
    a2, b2, c2 = a * a, b * b, c * c
    return a2 * a2 * a - 6.0 * b2 * b2 * b + 15.0 * c2 * c2 * c


@njit(cache=True, inline="always")
def slope_of(flag, R):
    """f'(R) of kernel ``flag`` (``Kernel.slope``): dW/dr = norm(h) f'(r / h) / h."""
    if flag == _CUBIC:
        a = max(2.0 - R, 0.0)
        b = max(1.0 - R, 0.0)
        return -0.5 * a * a + 2.0 * b * b
    if flag == _WENDLAND:
        a = max(1.0 - 0.5 * R, 0.0)
        return -5.0 * R * a * a * a
    a = max(3.0 - R, 0.0)
    b = max(2.0 - R, 0.0)
    c = max(1.0 - R, 0.0)
    a2, b2, c2 = a * a, b * b, c * c
    return -5.0 * (a2 * a2 - 6.0 * b2 * b2 + 15.0 * c2 * c2)


@njit(cache=True)
def kernel_norm(flag, h):
    """The 2-D normalisation (cm^-2) of kernel ``flag`` (``Kernel.norm``, the same operations)."""
    if flag == _CUBIC:
        return 15.0 / (7.0 * math.pi * h * h)
    if flag == _WENDLAND:
        return 7.0 / (4.0 * math.pi * h * h)
    return 7.0 / (478.0 * math.pi * h * h)


@njit(cache=True)
def kernel_w(flag, r, h):
    """W(r, h) (cm^-2) of kernel ``flag``, as ``Kernel.value``; exactly 0 from r = support on (r / h
    may round below the support factor there)."""
    if r >= SUPPORT_FACTORS[flag] * h:
        return 0.0
    return kernel_norm(flag, h) * shape_of(flag, r / h)


@njit(cache=True)
def kernel_dwdr(flag, r, h):
    """dW/dr (cm^-3) of kernel ``flag``, as ``Kernel.dwdr``; exactly 0 from the support on."""
    if r >= SUPPORT_FACTORS[flag] * h:
        return 0.0
    return kernel_norm(flag, h) / h * slope_of(flag, r / h)


@njit(cache=True)
def kernel_arrays(flag, r, h):
    """(W, dW/dr) of kernel ``flag`` on an array of distances (for checks; the loops call the scalars)."""
    w = np.empty(r.size)
    dw = np.empty(r.size)
    for k in range(r.size):
        w[k] = kernel_w(flag, r[k], h)
        dw[k] = kernel_dwdr(flag, r[k], h)
    return w, dw
