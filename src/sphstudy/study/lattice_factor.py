"""The lattice factor S(h/dx): why the optimum smoothing length sits where it does.

On a full square lattice of spacing dx the Brookshaw Laplacian of x^2 + y^2 is 4 S alpha, not
4 alpha, with S(h/dx) = -1/2 sum_j (V / dx^2) (r_j / h) h W'(r_j) over the lattice points j != 0
(V = dx^2): a sum that tends to the continuum value 1 only as h/dx grows. With ghosts, the SPH plate
then behaves like the exact plate with diffusivity S alpha, so its error at fixed h/dx tends, as n
grows, to the error of that wrong diffusivity (docs/method.md). The optimum is where S = 1.
"""
import numpy as np

from ..sph.kernels import KERNELS
from ..scenes import SCENES


def lattice_factor(h_over_dx, kernel="cubic_spline"):
    """S(h/dx) of ``kernel`` on an infinite unit lattice (dimensionless; 1 in the continuum)."""
    W = KERNELS[kernel]
    reach = int(np.ceil(W.support_factor * h_over_dx)) + 1
    i, j = np.meshgrid(np.arange(-reach, reach + 1), np.arange(-reach, reach + 1))
    r = np.hypot(i, j).ravel()
    r = r[r > 0]
    return float(-0.5 * np.sum(r * W.dwdr(r, h_over_dx)))


def lattice_factor_error(case, t):
    """The centre error (percent of Ti) at time ``t`` (s) that the lattice factor alone causes: the
    scene's exact field at diffusivity alpha against the same at S alpha, (T(alpha) - T(S alpha)) / Ti,
    at the middle of the scene's extent."""
    S = lattice_factor(case.h_over_dx, case.kernel)
    scene = SCENES[case.scene]
    width, height = scene.extent(case)
    centre = np.array([0.5 * width]), np.array([0.5 * height])
    exact = scene.exact(case, *centre, t)[0]
    shifted = scene.exact(case.replace(alpha=S * case.alpha), *centre, t)[0]
    return float((exact - shifted) / case.Ti * 100.0)
