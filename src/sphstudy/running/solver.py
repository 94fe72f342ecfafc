"""``solve`` and ``run_case``: one case from particles to its self-describing file content, run by
the one driver (``driver.drive``) over the problem of its kind (``problem_kind``): the fixed scenes'
(``fixed_problem``), or a moving scene's (SPH particles in closed-form motion, ``moving_particles``;
particles a flow carries, ``carried_particles``; the grid schemes, ``grid_problems``; the spectral
modes, ``spectral_problem``; what they share, ``moving_solver``).

A dt above the exact stability limit is refused before stepping (unless the case allows it), and a
run that leaves the maximum-principle band is stopped, as is one whose fields or errors are not all
finite; they raise ``RunFailure`` carrying a small failure record in place of a result.
"""
from ..cases import cost
from ..common.jit_cache import recovering
from ..common.progress import Progress
from ..common.workers import use_threads
from ..scenes import SCENES
from .driver import drive
from .outcome import RunFailure, case_attributes  # noqa: F401  (the names the API and the tests import)


def run_case(case, threads=None):
    """Run one case to t_end: an xarray Dataset of T, the exact T and the error (percent of Ti) at
    every output time, with the case's parameters, limits, timings and versions as attributes.
    ``threads``: numba's threads for its stepping; None, as ``sphstudy run --threads auto``: all
    this process's cores only for a case whose steps are long enough to share
    (``cost.threads_for``), else one.

    Raises RunFailure when dt exceeds the exact limit (status "refused") or the run becomes
    unstable or not finite (status "unstable").
    """
    use_threads(cost.threads_for(case, cost.usable_cores()) if threads is None else threads)
    return solve(case).to_xarray()


@recovering
def solve(case, progress=None):
    """``run_case`` without xarray: the content (``io.CaseData``) that ``write_case`` writes;
    ``progress`` (a ``progress.Progress``) follows the stepping. The attribute ``case_seconds`` is
    the wall time of the whole call (build, limits, dt rule, stepping, exact series, errors).

    Raises RunFailure when dt exceeds the exact limit (status "refused") or the run becomes
    unstable or not finite (status "unstable").
    """
    scene = SCENES[case.scene]
    return drive(case, problem_kind(case, scene), Progress() if progress is None else progress)


def problem_kind(case, scene):
    """The problem (its class) of a case, for ``driver.drive``: a fixed scene's (``fixed_problem``),
    or a moving scene's by how its material moves and the method: positions in closed form (the
    channel's rows) or carried by a velocity field (the cellular box). Each kind's module is
    imported here, when its kind is chosen, so that a run loads its own path only (docs/layout.md,
    "What a run imports")."""
    if not scene.moving:
        from .fixed_problem import FixedProblem
        return FixedProblem
    if scene.motion(case).carried:
        if case.method == "sph":
            from .carried_particles import FlowParticles
            return FlowParticles
        if case.method == "fd":
            from .grid_problems import BoxGrid
            return BoxGrid
        from .spectral_problem import BoxSpectral
        return BoxSpectral
    if case.method == "sph":
        from .moving_particles import Lagrangian
        return Lagrangian
    from .grid_problems import Grid
    return Grid
