"""Lattice and ghost layout against SPEC's rules, counted by hand on a 5 x 5 lattice."""
import numpy as np
import pytest

from sphstudy.sph.particles import dirichlet, wall_images, lattice

# 5 x 5 particles on [0, 4]^2: dx = 1. Reach 2.56 (h/dx = 1.28) images the two columns / rows
# nearest each wall: 2 x 5 per wall (the rows on the other walls included) and 2 x 2 per corner.
LAT = lattice(4.0, 4.0, 5)
REACH = 2.56


def test_lattice_includes_edges():
    assert LAT.x.size == 25 and LAT.dx == 1.0 and LAT.volume == 1.0
    assert LAT.held.sum() == 16 and LAT.interior.size == 9
    assert set(np.unique(LAT.x)) == {0.0, 1.0, 2.0, 3.0, 4.0}
    assert LAT.x[LAT.interior].min() == 1.0 and LAT.y[LAT.interior].max() == 3.0


def test_ghost_count_and_no_duplicates():
    g = wall_images(LAT, REACH, [dirichlet(0.0)] * 4)
    assert g.count == 4 * 10 + 4 * 4
    points = set(zip(g.x.round(12), g.y.round(12)))
    assert len(points) == g.count
    real = set(zip(LAT.x, LAT.y))
    assert not points & real
    assert np.all((g.x < 0) | (g.x > 4) | (g.y < 0) | (g.y > 4))


def test_ghosts_are_mirror_images_with_spec_signs():
    Tb = 3.0
    g = wall_images(LAT, REACH, [dirichlet(Tb)] * 4)
    sx, sy = LAT.x[g.source], LAT.y[g.source]
    corner = g.sign > 0
    # One reflection changes one coordinate, a corner image both, each to its mirror across 0 or 4.
    moved_x, moved_y = ~np.isclose(g.x, sx), ~np.isclose(g.y, sy)
    assert np.all(moved_x[~corner] ^ moved_y[~corner]) and np.all(moved_x[corner] & moved_y[corner])
    assert np.all((np.isclose(g.x, -sx) | np.isclose(g.x, 8 - sx))[moved_x])
    assert np.all((np.isclose(g.y, -sy) | np.isclose(g.y, 8 - sy))[moved_y])
    assert np.all((g.sign == -1)[~corner]) and np.all(g.offset[~corner] == 2 * Tb)
    assert np.all(g.offset[corner] == 0)
    # The wall value is the mean of a particle and its single image: T_g = 2 Tb - T_j.
    T = np.arange(25.0)
    Tg = g.offset + g.sign * T[g.source]
    np.testing.assert_allclose((Tg[~corner] + T[g.source][~corner]) / 2, Tb)
    np.testing.assert_allclose(Tg[corner], T[g.source][corner])


def test_edge_particles_not_imaged_across_their_own_wall():
    g = wall_images(LAT, REACH, [dirichlet(0.0)] * 4)
    on_left = LAT.x[g.source] == 0.0
    # A particle on x = 0 is imaged only across y = 0 or y = 4 (its x stays 0), never as a corner.
    assert np.all(g.x[on_left] == 0.0) and np.all(g.sign[on_left] == -1)
    assert on_left.sum() == 4  # (0, 1), (0, 2) below y=0 reach; (0, 2), (0, 3) above y=4


@pytest.mark.parametrize("reach, per_wall, per_corner", [(1.5, 5, 1), (2.0, 5, 1), (2.01, 10, 4)])
def test_reach_is_strict(reach, per_wall, per_corner):
    assert wall_images(LAT, reach, [dirichlet(0.0)] * 4).count == 4 * per_wall + 4 * per_corner
