"""Smoothing kernels: value W(r, h), radial derivative dW/dr and support radius, normalised in 2-D.

Every kernel has the same interface, so a new kernel is one class added to ``KERNELS``. The
functions are vectorised numpy (the operator is assembled once per case, so they are not hot).
Lengths in cm, W in cm^-2, dW/dr in cm^-3 (SPEC "Kernel").
"""
import numpy as np


class CubicSpline:
    """Monaghan & Lattanzio (1985) cubic B-spline, 2-D normalisation a2 = 15 / (7 pi h^2).

    W = a2 {2/3 - R^2 + R^3/2 (0 <= R < 1); (2 - R)^3 / 6 (1 <= R < 2); 0 (R >= 2)}, R = r / h.
    """

    name = "cubic_spline"
    support_factor = 2.0  # support radius / h

    def support(self, h):
        """Support radius (cm): W = 0 for r >= support(h)."""
        return self.support_factor * h

    @staticmethod
    def _norm(h):
        return 15.0 / (7.0 * np.pi * h * h)

    def value(self, r, h):
        """W(r, h) in cm^-2."""
        R = np.asarray(r, dtype=float) / h
        inner = 2.0 / 3.0 - R**2 + 0.5 * R**3
        outer = (2.0 - R) ** 3 / 6.0
        return self._norm(h) * np.where(R < 1.0, inner, np.where(R < 2.0, outer, 0.0))

    def dwdr(self, r, h):
        """dW/dr (cm^-3); zero at r = 0 and for r >= 2h."""
        R = np.asarray(r, dtype=float) / h
        inner = -2.0 * R + 1.5 * R**2
        outer = -0.5 * (2.0 - R) ** 2
        return self._norm(h) / h * np.where(R < 1.0, inner, np.where(R < 2.0, outer, 0.0))


KERNELS = {kernel.name: kernel for kernel in (CubicSpline(),)}
