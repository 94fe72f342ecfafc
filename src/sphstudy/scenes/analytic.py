"""What every exact series of the scenes shares: when to stop summing, the refusal of a time too
close to 0, and a sum over terms that bounds its memory.

Each scene's series (its modes, rates and coefficients) lives in the scene's module; each is
summed until the first omitted term is below round-off of the leading one, so the number of terms
adapts to t (a few at t >= 1 s, thousands near t = 0).
"""
import numpy as np

# Relative size of the first omitted term; below double-precision round-off.
TAIL = 1e-17
# Above this many terms (t of order 1e-9 L^2 / alpha) the series is refused rather than truncated.
MAX_TERMS = 2_000_000
# Terms times points summed at once, bounding the memory of many terms at many points.
_CHUNK_VALUES = 4_000_000


def check_time(t):
    """Raise ValueError for t < 0 (s): the series describe t >= 0 only."""
    if t < 0:
        raise ValueError(f"t = {t!r} s: the analytical solution needs t >= 0")


def counted_terms(count, t, size, shortest):
    """``count`` terms, or ValueError if more than MAX_TERMS are needed at ``t`` (s); ``size`` names
    the scene's length and alpha, ``shortest`` is the smallest t the series can be summed for."""
    if count > MAX_TERMS:
        raise ValueError(f"t = {t!r} s is too close to 0 for the series to converge within {MAX_TERMS} "
                         f"terms ({size}); use t >= {shortest:g} s")
    return count


def modal_sum(terms, weight, mode, shape):
    """sum_n weight(terms)_n mode(terms)_n over ``terms`` (one value per term: wave numbers or
    roots), in chunks of terms; ``mode(chunk)`` has shape (len(chunk), *shape)."""
    result = np.zeros(shape)
    chunk = max(1, _CHUNK_VALUES // max(int(np.prod(shape)), 1))
    for start in range(0, terms.size, chunk):
        part = terms[start:start + chunk]
        result += np.tensordot(weight(part), mode(part), axes=1)
    return result
