"""The assembled operator against the lattice factor, symmetry and the ghost rule's row sums."""
import numpy as np
import pytest

from sphstudy.sph.kernels import KERNELS
from sphstudy.sph.neighbours import pairs_within
from sphstudy.methods.operators import assemble, assemble_full
from sphstudy.sph.particles import dirichlet, wall_images, lattice, no_ghosts
from sphstudy.cases import cost
from sphstudy.sph import spmv
from sphstudy.study.lattice_factor import lattice_factor

KERNEL = KERNELS["cubic_spline"]


def build(n=21, L=10.0, h_over_dx=1.28, ghost=True, alpha=1.0, Tb=0.0):
    lat = lattice(L, L, n)
    h = h_over_dx * lat.dx
    ghosts = wall_images(lat, KERNEL.support(h), [dirichlet(Tb)] * 4) if ghost else no_ghosts()
    return lat, ghosts, h


@pytest.mark.parametrize("kernel", sorted(KERNELS))
@pytest.mark.parametrize("h_over_dx", [0.9, 1.0, 1.28, 1.5, 2.0])
@pytest.mark.parametrize("alpha", [1.0, 2.5])
def test_quadratic_field_gives_lattice_factor(kernel, h_over_dx, alpha):
    """f_i(x^2 + y^2) = 4 S(h/dx) alpha on a particle whose support lies inside the lattice."""
    lat, ghosts, h = build(n=41, h_over_dx=h_over_dx, ghost=False, alpha=alpha)
    M, c, _ = assemble_full(lat, ghosts, KERNELS[kernel], "brookshaw", h, alpha)
    centre = np.flatnonzero((lat.x == 5.0) & (lat.y == 5.0))[0]
    row = np.searchsorted(lat.interior, centre)
    f = M @ (lat.x**2 + lat.y**2) + c
    assert f[row] == pytest.approx(4 * lattice_factor(h_over_dx, kernel) * alpha, rel=1e-12)


def test_lattice_factor_tends_to_one_for_wide_kernels():
    """The lattice sum approaches the integral -1/2 int r W' dA = 1 as h/dx grows."""
    assert abs(lattice_factor(4.0) - 1) < 1e-3 < abs(lattice_factor(0.8) - 1)


@pytest.mark.parametrize("kernel", sorted(KERNELS))
def test_every_kernel_tends_to_the_continuum_laplacian(kernel):
    assert abs(lattice_factor(4.0, kernel) - 1) < 2e-3


def test_lattice_factor_crosses_one_just_below_the_optimum():
    """S - 1 changes sign between h/dx = 1.2 and 1.25: where the study's centre error crosses zero."""
    assert lattice_factor(1.2) < 1 < lattice_factor(1.25) < lattice_factor(1.28)


@pytest.mark.parametrize("ghost", [False, True])
@pytest.mark.parametrize("h_over_dx", [1.0, 1.28, 2.0])
@pytest.mark.slow
def test_interior_block_symmetric_negative_definite(ghost, h_over_dx):
    lat, ghosts, h = build(h_over_dx=h_over_dx, ghost=ghost)
    op = assemble(lat, ghosts, KERNEL, "brookshaw", h, 1.0, 0.0)
    A = op.A.toarray()
    assert np.abs(A - A.T).max() <= 1e-13 * np.abs(A).max()
    assert np.linalg.eigvalsh(A).max() < 0


@pytest.mark.parametrize("h_over_dx", [1.1, 1.28, 1.7])
def test_row_sums_follow_the_ghost_rule(h_over_dx):
    """M 1 = sum over single-image ghosts g of 2 K_ig (corner images and real neighbours cancel)."""
    lat, ghosts, h = build(h_over_dx=h_over_dx)
    M, c, _ = assemble_full(lat, ghosts, KERNEL, "brookshaw", h, 1.0)
    expected = np.zeros(lat.interior.size)
    for row, p in enumerate(lat.interior):
        r = np.hypot(lat.x[p] - ghosts.x, lat.y[p] - ghosts.y)
        single = (ghosts.sign < 0) & (r < 2 * h)
        expected[row] = np.sum(2 * 2 * lat.volume * KERNEL.dwdr(r[single], h) / r[single])
    np.testing.assert_allclose(M @ np.ones(lat.x.size), expected, rtol=1e-12, atol=1e-12)
    assert np.any(expected != 0)
    M0, _, _ = assemble_full(lat, no_ghosts(), KERNEL, "brookshaw", h, 1.0)
    np.testing.assert_allclose(M0 @ np.ones(lat.x.size), 0, atol=1e-12)


def test_uniform_wall_temperature_is_steady():
    """With every particle and wall at Tb the right-hand side vanishes (ghosts carry Tb too)."""
    Tb = 7.0
    lat, ghosts, h = build(Tb=Tb)
    op = assemble(lat, ghosts, KERNEL, "brookshaw", h, 1.0, Tb)
    f = op.A @ np.full(op.A.shape[0], Tb) + op.b
    assert np.abs(f).max() < 1e-10 * np.abs(op.b).max()


def test_cell_list_finds_the_brute_force_pairs():
    rng = np.random.default_rng(1)
    px, py = rng.uniform(-1, 3, 400), rng.uniform(0, 2, 400)
    qx, qy = px[:150], py[:150]
    qi, pj = pairs_within(qx, qy, px, py, 0.3)
    d = np.hypot(qx[:, None] - px[None, :], qy[:, None] - py[None, :])
    expected = set(zip(*np.nonzero((d > 0) & (d < 0.3))))
    assert set(zip(qi, pj)) == expected and len(qi) == len(expected)


@pytest.mark.parametrize("ghost", [False, True])
def test_stencil_split_product_equals_sparse_product(ghost):
    lat, ghosts, h = build(n=31, ghost=ghost)
    op = assemble(lat, ghosts, KERNEL, "brookshaw", h, 1.0, 0.0)
    first, last, rows = op.parts.first, op.parts.last, op.parts.rows
    assert last - first > 0.5 * op.A.shape[0] and rows.size < op.A.shape[0]
    u = np.random.default_rng(2).uniform(0, 100, op.A.shape[0])
    out = np.empty_like(u)
    spmv.apply(op.parts, op.b, u, out)
    np.testing.assert_allclose(out, op.A @ u + op.b, rtol=0, atol=1e-12 * np.abs(op.A @ u).max())


@pytest.mark.parametrize("h_over_dx", [0.6, 1.28, 2.0, 3.0])
@pytest.mark.slow
def test_lanczos_extremes_match_dense_eigenvalues(h_over_dx):
    from sphstudy.methods.stability import lanczos_extreme
    import scipy.linalg

    lat, ghosts, h = build(n=31, h_over_dx=h_over_dx)
    A = assemble(lat, ghosts, KERNEL, "brookshaw", h, 1.0, 0.0).A
    exact = scipy.linalg.eigvalsh(A.toarray())
    start = np.random.default_rng(3).standard_normal(A.shape[0])
    assert lanczos_extreme(A, start, "lowest", max_steps=400) == pytest.approx(exact[0], rel=1e-6)
    assert lanczos_extreme(A, start, "highest", max_steps=400) == pytest.approx(exact[-1], rel=1e-6)


@pytest.mark.parametrize("name, value", [("h_over_dx", 1.5), ("ghost", True), ("jitter", 0.1)])
def test_a_method_refuses_the_parameters_it_does_not_declare(name, value):
    """FD lists no kernel parameters: a value other than its fixed one (or the default) is refused."""
    from sphstudy import Case, CaseError
    from sphstudy.methods.spatial import METHODS

    assert name in METHODS["sph"].uses and name not in METHODS["fd"].uses
    Case(method="sph", **{name: value})
    with pytest.raises(CaseError, match=rf"^{name}\b.*only used with method: sph"):
        Case(method="fd", **{"ghost": False, name: value})


@pytest.mark.parametrize("method, settings", [("sph", {"ghost": True}), ("sph", {"ghost": False}),
                                              ("fd", {"ghost": False})])
def test_each_method_record_builds_its_operator_and_estimates_its_neighbours(method, settings):
    """A record's ``build`` gives the interior operator; its neighbour estimate (the memory
    estimate's) is the mean interior neighbour count within 10 % (fewer next to walls without ghosts)."""
    from sphstudy import Case
    from sphstudy.methods.operators import Operator
    from sphstudy.methods.spatial import METHODS

    case = Case(method=method, n=21, **settings)
    lat, op, ghosts = METHODS[method].build(case)
    assert isinstance(op, Operator) and op.A.shape == (lat.interior.size,) * 2
    assert op.neighbours.mean() == pytest.approx(cost.neighbours_estimate(case), rel=0.1)
