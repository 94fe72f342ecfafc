"""A smoothing length that varies in space: one value at the walls, another in the interior.

h_i = h (1 + (r - 1) s(d_i / (b dx))), with h = h_over_dx dx the interior value, r = h_wall_ratio,
b = h_blend, d_i the distance of particle i to the nearest wall (the scene's ``wall_distance``)
and s the C1 smooth step s(q) = (1 - q)^2 (1 + 2q) for 0 <= q < 1, 0 beyond: h_i = r h on a wall,
h from b dx inside on, monotone in between, with no kink where the blend ends (s(1) = s'(1) = 0)
nor at the wall (s'(0) = 0). With r = 1 every h_i is h exactly (the paper's constant h).

A pair takes the mean h_ij = (h_i + h_j) / 2 (``operator.sph_pairs``), so Brookshaw's pair weight
stays symmetric, K_ij = K_ji, and so does the operator.
"""
import numpy as np

from ..scenes import SCENES


def blend(q):
    """The smooth step s(q) = (1 - q)^2 (1 + 2q) on [0, 1), 1 below 0 and 0 from 1 on."""
    q = np.clip(np.asarray(q, dtype=float), 0.0, 1.0)
    return (1.0 - q) ** 2 * (1.0 + 2.0 * q)


def smoothing_lengths(case, x, y):
    """h_i (cm) of the particles at (x, y) for ``case`` (module doc)."""
    distance = SCENES[case.scene].wall_distance(case, np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    return case.h * (1.0 + (case.h_wall_ratio - 1.0) * blend(distance / (case.h_blend * case.dx)))
