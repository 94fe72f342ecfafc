"""The algebra of an explicit scheme's stability, exact where it can be: polynomials with fraction
coefficients, a Runge-Kutta scheme's Butcher ``Tableau`` and its stability polynomial, and the
``Amplification`` matrix of a step on du/dt = lambda u, with its spectral radius and its real
stability interval (what the integrator records, the cost model and ``nonsymmetric``'s
complex-plane limits read). Plain Python and numpy: the records are read without the loops.
"""
import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np


def _polynomial(coefficients):
    """A polynomial's coefficients, ascending, as exact fractions with trailing zeros dropped."""
    exact = [Fraction(c) for c in coefficients]
    while len(exact) > 1 and exact[-1] == 0:
        exact.pop()
    return tuple(exact)


def _times(p, q):
    """The product of two polynomials (exact coefficients, ascending)."""
    product = [Fraction(0)] * (len(p) + len(q) - 1)
    for i, a in enumerate(p):
        for j, c in enumerate(q):
            product[i + j] += a * c
    return _polynomial(product)


def _plus(p, q, scale=1):
    """p + scale q (exact coefficients, ascending)."""
    n = max(len(p), len(q))
    return _polynomial([(p[i] if i < len(p) else 0) + scale * (q[i] if i < len(q) else 0)
                        for i in range(n)])


def _negative_real_roots(p):
    """The real roots z < 0 of the polynomial p (ascending coefficients; a root at 0 is divided out
    first), from numpy's companion-matrix eigenvalues."""
    p = list(p)
    while len(p) > 1 and p[0] == 0:
        p.pop(0)
    if len(p) < 2:
        return []
    roots = np.roots([float(c) for c in reversed(p)])
    real = roots[np.abs(roots.imag) <= 1e-12 * np.maximum(1.0, np.abs(roots))].real
    return [float(z) for z in real if z < 0.0]


@dataclass(frozen=True)
class Tableau:
    """Butcher tableau of an explicit Runge-Kutta scheme: ``a``, one row per stage, row i holding
    a_i0 .. a_i,i-1 (the strictly lower triangle, so the first row is empty), and the weights ``b``;
    the nodes c_i are the row sums. Entries are exact fractions (ints or strings such as "1/6")."""

    a: tuple
    b: tuple

    def __post_init__(self):
        a = tuple(tuple(Fraction(x) for x in row) for row in self.a)
        b = tuple(Fraction(x) for x in self.b)
        if len(a) != len(b) or any(len(row) != i for i, row in enumerate(a)):
            raise ValueError("a tableau needs one row of a per weight, row i with i entries")
        if sum(b) != 1:
            raise ValueError(f"the weights of a consistent tableau sum to 1, not {sum(b)}")
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)

    @property
    def c(self):
        """The nodes: stage i is evaluated at t + c_i dt."""
        return tuple(sum(row, Fraction(0)) for row in self.a)

    @property
    def stages(self):
        return len(self.b)

    def stability_polynomial(self):
        """R(z) with u^{k+1} = R(dt lambda) u^k on du/dt = lambda u, coefficients ascending (exact):
        R(z) = 1 + sum_k z^k b^T a^(k-1) 1, a polynomial of degree <= stages for an explicit
        tableau."""
        coefficients, v = [Fraction(1)], [Fraction(1)] * self.stages
        for _ in range(self.stages):
            coefficients.append(sum(bi * vi for bi, vi in zip(self.b, v)))
            v = [sum((aij * v[j] for j, aij in enumerate(row)), Fraction(0)) for row in self.a]
        return _polynomial(coefficients)


@dataclass(frozen=True)
class Amplification:
    """An explicit scheme applied to du/dt = lambda u: its state is multiplied each step by a matrix
    M(z), z = dt lambda, whose entries are polynomials in z (``matrix``: rows of entries, each entry
    its coefficients, ascending, exact). 1 x 1 for a one-step scheme (M = [[R(z)]]); 2 x 2 for the
    leapfrog's (T^{m-1}, T^{m-1/2}). The scheme is stable at z iff the spectral radius of M(z) is
    at most 1 (``radius``); ``interval()`` is where that first fails on the negative real axis."""

    matrix: tuple

    def __post_init__(self):
        matrix = tuple(tuple(_polynomial(entry) for entry in row) for row in self.matrix)
        if len(matrix) not in (1, 2) or any(len(row) != len(matrix) for row in matrix):
            raise ValueError("an amplification matrix is 1 x 1 or 2 x 2")
        object.__setattr__(self, "matrix", matrix)

    @classmethod
    def of(cls, polynomial):
        """The amplification [[R(z)]] of a one-step scheme with stability polynomial R (ascending)."""
        return cls(((tuple(polynomial),),))

    def characteristic(self):
        """(trace, determinant) of M(z) as polynomials in z (exact, ascending); for 1 x 1, (R, R)."""
        m = self.matrix
        if len(m) == 1:
            return m[0][0], m[0][0]
        return _plus(m[0][0], m[1][1]), _plus(_times(m[0][0], m[1][1]), _times(m[0][1], m[1][0]), -1)

    def radius(self, z):
        """Spectral radius of M(z), elementwise over the complex array z."""
        z = np.asarray(z, complex)
        evaluate = lambda p: np.polynomial.polynomial.polyval(z, [float(c) for c in p])  # noqa: E731
        if len(self.matrix) == 1:
            return np.abs(evaluate(self.matrix[0][0]))
        trace, det = (evaluate(p) for p in self.characteristic())
        d = np.sqrt(trace * trace - 4.0 * det + 0j)
        return 0.5 * np.maximum(np.abs(trace + d), np.abs(trace - d))

    def interval(self):
        """Length c of the stability interval [-c, 0] in units of dt lambda: the negative real z
        nearest 0 where an eigenvalue mu of M(z) reaches the unit circle, mu = 1 (det(I - M) = 0),
        mu = -1 (det(I + M) = 0) or, for 2 x 2, a complex pair (det M = 1 with trace^2 < 4 det M);
        exact roots of polynomials, so c is known to round-off. inf if there is none."""
        trace, det = self.characteristic()
        if len(self.matrix) == 1:
            candidates = _negative_real_roots(_plus((1,), trace, -1))  # R = 1
            candidates += _negative_real_roots(_plus((1,), trace))  # R = -1
        else:
            candidates = _negative_real_roots(_plus(_plus((1,), trace, -1), det))
            candidates += _negative_real_roots(_plus(_plus((1,), trace), det))
            candidates += [z for z in _negative_real_roots(_plus(det, (1,), -1))
                           if _complex_pair(trace, det, z)]
        return -max(candidates) if candidates else math.inf


def _complex_pair(trace, det, z):
    """Whether M(z)'s eigenvalues are a complex pair at real z: trace^2 < 4 det."""
    value = lambda p: float(np.polynomial.polynomial.polyval(z, [float(c) for c in p]))  # noqa: E731
    return value(trace) ** 2 < 4.0 * value(det)
