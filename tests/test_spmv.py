"""The split product of ``spmv`` against scipy's A @ u + b: lattices of every shape, no shared stencil,
one thread against two (numba's cache of the threaded product: tests/test_compile_cost.py)."""
import numba
import numpy as np
import pytest
import scipy.sparse as sp

from sphstudy import Case
from sphstudy.sph import spmv
from sphstudy.running.fixed_problem import build


def product(parts, b, u):
    out = np.full_like(u, np.nan)  # a row that apply leaves unwritten stays NaN
    spmv.apply(parts, b, u, out)
    return out


def assert_product(A, b, parts=None):
    """apply(plan(A)) equals A @ u + b to round-off for a random u."""
    u = np.random.default_rng(7).uniform(-100, 100, A.shape[0])
    expected = A @ u + b
    got = product(spmv.plan(A) if parts is None else parts, b, u)
    scale = np.abs(A.data).max(initial=0) * np.abs(u).max(initial=0)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12 * scale)


def correction_size(parts):
    """Nonzeros of the CSR correction."""
    return parts.data.size


@pytest.mark.parametrize("ghost", [False, True])
@pytest.mark.parametrize("h_over_dx", [0.6, 1.0, 1.28, 2.0, 3.0])
@pytest.mark.parametrize("n", [20, 21])
def test_lattice_product(n, h_over_dx, ghost):
    op = build(Case(n=n, h_over_dx=h_over_dx, ghost=ghost))[2]
    assert_product(op.A, op.b, op.parts)
    first, last = op.parts.first, op.parts.last
    # The stencil carries the product: it spans most rows and leaves a small correction (at
    # h/dx = 3 on this small lattice the walls' rows are a large part of it).
    assert last - first > 0.8 * op.A.shape[0]
    assert correction_size(op.parts) < 0.4 * op.A.nnz


def test_rectangle_product():
    op = build(Case(n=21, H=5.0))[2]
    assert op.A.shape[0] == 19 * 9
    assert_product(op.A, op.b, op.parts)


def test_finite_difference_product():
    op = build(Case(method="fd", ghost=False, n=21))[2]
    assert_product(op.A, op.b, op.parts)


def test_jittered_particles_take_plain_csr():
    """No two rows share a stencil: the span is empty and the correction is all of A."""
    op = build(Case(n=21, jitter=0.2))[2]
    first, last = op.parts.first, op.parts.last
    assert first == last and correction_size(op.parts) == op.A.nnz
    assert_product(op.A, op.b, op.parts)


@pytest.mark.parametrize("perturbation", [1e-3, 1e-9])
def test_perturbed_weights_take_plain_csr(perturbation):
    """Weights that differ by more than round-off are not shared, however little they differ."""
    A = build(Case(n=21))[2].A.copy()
    A.data *= 1 + perturbation * np.random.default_rng(1).standard_normal(A.nnz)
    parts = spmv.plan(A)
    assert parts.first == parts.last and correction_size(parts) == A.nnz
    assert_product(A, np.ones(A.shape[0]), parts)


@pytest.mark.parametrize("size", [1, 2, 50, 400])
def test_random_symmetric_matrix(size):
    R = sp.random(size, size, density=0.05, random_state=size, format="csr")
    A = (R + R.T + sp.identity(size)).tocsr()
    A.sort_indices()
    assert_product(A, np.random.default_rng(size).standard_normal(size))


def test_banded_matrix_uses_the_stencil_to_the_matrix_ends():
    """A Toeplitz band: every row shares the stencil once the columns outside the matrix are
    dropped, so there is no correction at all."""
    n = 300
    A = sp.diags([np.full(n - abs(o), 1.0 + o) for o in (-7, -1, 0, 2, 5)], [-7, -1, 0, 2, 5],
                 format="csr")
    parts = spmv.plan(A)
    assert (parts.first, parts.last) == (0, n) and correction_size(parts) == 0
    assert_product(A, np.zeros(n), parts)


def test_empty_and_zero_matrices():
    assert_product(sp.csr_matrix((0, 0)), np.zeros(0))
    assert_product(sp.csr_matrix((5, 5)), np.arange(5.0))


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="numba has one thread")
@pytest.mark.parametrize("jitter", [0.0, 0.2])
def test_two_threads_give_the_one_thread_product(jitter):
    op = build(Case(n=161, jitter=jitter))[2]
    assert op.A.shape[0] >= spmv._THREADED_ROWS  # large enough for the threaded loop
    u = np.random.default_rng(3).uniform(0, 100, op.A.shape[0])
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = product(op.parts, op.b, u)
        numba.set_num_threads(2)
        two = product(op.parts, op.b, u)
    finally:
        numba.set_num_threads(before)
    scale = np.abs(op.A.data).max() * np.abs(u).max()
    np.testing.assert_allclose(two, one, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(two, op.A @ u + op.b, rtol=0, atol=1e-12 * scale)
