"""The spatial methods: one ``Method`` record per method in ``METHODS`` (SPH, the finite-difference
reference, Fourier pseudo-spectral), saying which Case parameters it uses and fixes and how its
cases are named, and which function of ``operators`` builds its operator. Plain data: a case's
checks and the planning of a study read them without scipy or numba.
"""
import math
from dataclasses import dataclass, field

from ..sph.kernels import KERNELS


@dataclass(frozen=True)
class Method:
    """A spatial method: the method-specific Case parameters it ``uses``, the values it fixes for
    the others (``fixes``; the rest keep their defaults), those its file names always show after n
    and its name (``head``), the neighbours of an interior particle (a function of the case, for
    the memory estimate), and its ``builder``: a function of the ``operators`` module giving the
    function there that builds a case (None for a method without a fixed operator)."""

    name: str
    builder: object
    uses: tuple
    neighbours: object
    fixes: dict = field(default_factory=dict)
    head: tuple = ()

    def build(self, case):
        """(lattice, operator, ghosts) of ``case`` by this method (``operators``, with its scipy and
        numba, imported here: planning reads the records without them)."""
        from . import operators
        return self.builder(operators)(case)


METHODS = {record.name: record for record in (
    # SPH's neighbours: the lattice sites within the kernel's support, pi s^2 / dx^2, at the
    # largest h (with h_wall_ratio != 1 the smoothing length varies: smoothing.py).
    Method("sph", builder=lambda operators: operators.sph_method,
           uses=("h_over_dx", "h_wall_ratio", "ghost", "kernel", "laplacian", "jitter"),
           neighbours=lambda case: math.pi * (KERNELS[case.kernel].support(case.h_range[1])
                                              / case.dx) ** 2,
           head=("h_over_dx", "ghost")),
    # The five-point finite-difference reference: no kernel, so no h and no ghost particles.
    Method("fd", builder=lambda operators: operators.fd_method, uses=(), neighbours=lambda case: 4.0,
           fixes={"ghost": False}),
    # Fourier pseudo-spectral on a periodic box (the scenes that list it in ``Scene.methods``):
    # no fixed operator to build; the moving solver steps it (spectral_problem.BoxSpectral).
    Method("spectral", builder=None, uses=(), neighbours=lambda case: 4.0, fixes={"ghost": False}),
)}
