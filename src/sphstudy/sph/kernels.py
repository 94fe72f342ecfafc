"""Smoothing kernels: value W(r, h), radial derivative dW/dr and support radius, normalised in 2-D.

Every kernel has the same interface (``Kernel``): its 2-D normalisation, its shape f(R) and
f'(R) in R = r / h, and its support radius in units of h, so a new kernel is one class added to
``KERNELS``. The functions are vectorised numpy (the operator is assembled once per case, so they
are not hot). Lengths in cm, W in cm^-2, dW/dr in cm^-3. Plain numpy: a case's checks and a
study's planning read the registry without numba.

The compiled loops of moving particles take a kernel as its integer flag (``KERNEL_FLAGS``,
numbered in the order of ``KERNELS``) and evaluate it by ``compiled_kernels``.
"""
import numpy as np


class Kernel:
    """W(r, h) = norm(h) f(r / h), dW/dr = norm(h) f'(r / h) / h, zero from support_factor h on."""

    name = ""
    support_factor = 0.0  # support radius / h

    def support(self, h):
        """Support radius (cm): W = 0 for r >= support(h)."""
        return self.support_factor * h

    def value(self, r, h):
        """W(r, h) in cm^-2."""
        return self.norm(h) * self.shape(np.asarray(r, dtype=float) / h)

    def dwdr(self, r, h):
        """dW/dr (cm^-3); zero at r = 0 and from the support radius on."""
        return self.norm(h) / h * self.slope(np.asarray(r, dtype=float) / h)


class CubicSpline(Kernel):
    """Monaghan & Lattanzio (1985) cubic B-spline, 2-D normalisation a2 = 15 / (7 pi h^2).

    W = a2 {2/3 - R^2 + R^3/2 (0 <= R < 1); (2 - R)^3 / 6 (1 <= R < 2); 0 (R >= 2)}, R = r / h.
    """

    name = "cubic_spline"
    support_factor = 2.0

    @staticmethod
    def norm(h):
        return 15.0 / (7.0 * np.pi * h * h)

    @staticmethod
    def shape(R):
        inner = 2.0 / 3.0 - R**2 + 0.5 * R**3
        outer = (2.0 - R) ** 3 / 6.0
        return np.where(R < 1.0, inner, np.where(R < 2.0, outer, 0.0))

    @staticmethod
    def slope(R):
        inner = -2.0 * R + 1.5 * R**2
        outer = -0.5 * (2.0 - R) ** 2
        return np.where(R < 1.0, inner, np.where(R < 2.0, outer, 0.0))


class WendlandC2(Kernel):
    """Wendland (1995) C2 function with support 2h (Dehnen & Aly 2012's scaling), 2-D
    normalisation 7 / (4 pi h^2): W = a {(1 - R/2)^4 (2R + 1) (0 <= R < 2); 0 (R >= 2)}.
    Its Fourier transform is positive, so it does not pair particles up for wide supports."""

    name = "wendland_c2"
    support_factor = 2.0

    @staticmethod
    def norm(h):
        return 7.0 / (4.0 * np.pi * h * h)

    @staticmethod
    def shape(R):
        return np.where(R < 2.0, (1.0 - 0.5 * R) ** 4 * (2.0 * R + 1.0), 0.0)

    @staticmethod
    def slope(R):
        return np.where(R < 2.0, -5.0 * R * (1.0 - 0.5 * R) ** 3, 0.0)


class QuinticSpline(Kernel):
    """Morris (1996) quintic spline with support 3h, 2-D normalisation 7 / (478 pi h^2):
    W = a {(3-R)^5 - 6 (2-R)^5 + 15 (1-R)^5 (R < 1); (3-R)^5 - 6 (2-R)^5 (1 <= R < 2);
    (3-R)^5 (2 <= R < 3); 0 (R >= 3)}."""

    name = "quintic_spline"
    support_factor = 3.0

    @staticmethod
    def norm(h):
        return 7.0 / (478.0 * np.pi * h * h)

    @staticmethod
    def _terms(R, power, weight):
        """sum over the spline's knots k = 3, 2, 1 of c_k (k - R)^power for the knots beyond R."""
        total = np.zeros_like(R)
        for knot, c in ((3.0, 1.0), (2.0, -6.0), (1.0, 15.0)):
            total += np.where(R < knot, c * weight * (knot - R) ** power, 0.0)
        return total

    def shape(self, R):
        return self._terms(R, 5, 1.0)

    def slope(self, R):
        return self._terms(R, 4, -5.0)


KERNELS = {kernel.name: kernel for kernel in (CubicSpline(), WendlandC2(), QuinticSpline())}
KERNEL_FLAGS = {name: flag for flag, name in enumerate(KERNELS)}  # the integer the compiled loops take
SUPPORT_FACTORS = np.array([kernel.support_factor for kernel in KERNELS.values()])  # by flag


def flag_of(name):
    """The flag (``KERNEL_FLAGS``) of the kernel ``name``; ValueError for a name not in ``KERNELS``."""
    if name not in KERNEL_FLAGS:
        raise ValueError(f"unknown kernel {name!r}; one of {', '.join(KERNELS)}")
    return KERNEL_FLAGS[name]
