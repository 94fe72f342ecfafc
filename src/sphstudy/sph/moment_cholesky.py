"""The consistent Laplacian's one test of a singular moment matrix, in plain Python: ``scaled_cholesky``
factorises a 5 x 5 moment matrix in place (the moving particles' solve goes on with the factor) and
says whether it is regular. ``compiled_moments`` compiles this same function for the fixed operator's
matrices and the moving particles' solve; a case's planning check (``consistent.fits_on_lattice``,
one matrix) calls it as it stands, so planning a study needs no numba.
"""
import math

# The one singularity criterion of a moment matrix, for the fixed operator (``consistent.conditioned``),
# the planning check and the moving particles' compiled solve alike (``scaled_cholesky``): some
# squared pivot of its Cholesky factorisation is not above this times its largest diagonal entry.
# Each squared pivot is at least the smallest eigenvalue and the largest diagonal entry at most the
# largest, so this refuses a matrix whose neighbours are too few or too nearly on one conic through
# the particle to fix five derivatives (h/dx <= 1/sqrt(2) on a lattice), and a moment that is merely
# tiny (the diagonal neighbours just inside the support), which a Jacobi-scaled test alone would pass.
SMALLEST_PIVOT = 1e-10


def scaled_cholesky(L, s):
    """Whether the symmetric 5 x 5 matrix M, its lower triangle in ``L``, is regular by the one
    criterion (``SMALLEST_PIVOT``); in place: s = 1 / sqrt(diag M), L = the lower Cholesky factor
    of S M S (S = diag s), the factorisation the moving particles' solve goes on with. M's own
    squared pivots are S M S's times M's diagonal entries. False at once for a diagonal entry not
    positive (a zero moment: collinear neighbours) or a pivot too small (L and s then unfinished)."""
    largest = 0.0
    for a in range(5):
        if not L[a, a] > 0.0:
            return False
        s[a] = 1.0 / math.sqrt(L[a, a])
        largest = max(largest, L[a, a])
    for a in range(5):
        for b in range(a + 1):
            v = L[a, b] * s[a] * s[b]
            for c in range(b):
                v -= L[a, c] * L[b, c]
            if a == b:
                if not v * L[a, a] > SMALLEST_PIVOT * largest:  # L[a, a]: still M's entry
                    return False
                L[a, a] = math.sqrt(v)
            else:
                L[a, b] = v / L[b, b]
    return True
