"""The grid schemes of the moving scenes, problems of the one case driver (``moving_solver``'s
module doc): on the channel's lattice the Eulerian grid with MUSCL or WENO5 advection or the grid
sheared with the flow (``Grid``), on the periodic box conservative fluxes of a divergence-free flow
(``BoxGrid``); dt limited by the scheme's CFL limit and the diffusive one.
"""
import numpy as np

from ..motion import advection, grid_schemes
from ..stepping.integrators import INTEGRATORS
from ..stepping.timestep import MAX_STRAIN_PER_STEP
from .moving_solver import BoxLattice, Stepped, dt_limits


class Grid(Stepped):
    """A grid scheme on the plates' lattice: the Eulerian grid with MUSCL or WENO5 advection, or
    the grid sheared with the flow (pure anisotropic diffusion: ``advection.comoving_rhs``)."""

    def __init__(self, case, scene):
        self.case, self.scene, self.nx = case, scene, scene.columns(case)
        self.dx = case.dx
        self.wall_rows = (0, case.n - 1)
        ny = case.n
        x = np.tile(np.arange(self.nx) * case.dx, ny)
        y = np.repeat(np.arange(ny) * case.dx, self.nx)
        self.grid = scene.initial(case, x, y).reshape(ny, self.nx)
        self.grid[0] = self.grid[-1] = scene.held_temperature(case)
        self.u = scene.velocity(case, np.arange(ny) * case.dx)
        self.out = np.empty_like(self.grid)
        self.u0 = self.grid[1:-1].ravel().copy()
        self.row = np.repeat(np.arange(1, ny - 1), self.nx)
        self.column = np.tile(np.arange(self.nx), ny - 2)
        self.comoving = case.advection == "comoving"
        self.scheme = grid_schemes.ADVECTION[case.advection]
        self.monotone = case.advection == "muscl"
        interval = INTEGRATORS[case.integrator].interval
        self.rate, self.period = scene.motion(case).rate, scene.extent(case)[0]
        strain = self.rate * case.t_end if self.comoving else 0.0
        limits = {"diffusion": grid_schemes.diffusive_limit(case.alpha, case.dx, strain, interval)}
        if not self.comoving:
            limits["cfl"] = grid_schemes.advective_limit(float(np.abs(self.u).max()), case.dx, self.scheme)
        self.limits = dt_limits(limits)
        # The co-moving grid's operator changes with the strain, as the moving particles' does.
        self.accuracy = ({"dt_strain_per_step": MAX_STRAIN_PER_STEP / self.rate}
                         if self.comoving and self.rate else {})
        self.counts = {"n_particles": ny * self.nx, "n_interior": (ny - 2) * self.nx, "n_ghosts": 0,
                      "neighbours_min": 4, "neighbours_max": 4, "neighbours_mean": 4.0,
                      "dt_limit_monaghan_cleary": np.nan}

    def f(self, t, u, out):
        self.grid[1:-1] = u.reshape(self.case.n - 2, self.nx)
        if self.comoving:
            advection.comoving_rhs(self.grid, self.rate * t, self.case.dx, self.case.alpha, self.out)
        else:
            advection.advection_diffusion_rhs(self.grid, self.u, self.case.dx, self.case.alpha,
                                              self.scheme, self.out)
        out[:] = self.out[1:-1].ravel()

    def positions(self, t, state):
        y = self.row * self.case.dx
        x = self.column * self.case.dx
        if self.comoving:  # the grid's rows move with the flow
            x = np.mod(x + self.scene.velocity(self.case, y) * t, self.period)
        return x, y


class BoxGrid(BoxLattice):
    """A grid scheme on the periodic box: conservative WENO5 or MUSCL fluxes of face velocities
    differenced from the stream function (so the discrete flow is exactly divergence-free), the
    five-point diffusion (``advection.periodic_advection_diffusion_rhs``), SSP-RK3."""

    def __init__(self, case, scene):
        super().__init__(case, scene)
        self.scheme = grid_schemes.ADVECTION[case.advection]
        self.u_face, self.v_face = advection.taylor_green_faces(self.n, self.L, scene.speed(case))
        self.u0 = scene.initial(case, self.x0, self.y0)
        self.grid = np.empty((self.n, self.n))
        self.out = np.empty_like(self.grid)
        self.monotone = case.advection == "muscl"
        interval = INTEGRATORS[case.integrator].interval
        self.limits = dt_limits({
            "diffusion": grid_schemes.diffusive_limit(case.alpha, self.dx, 0.0, interval),
            "cfl": grid_schemes.advective_limit(float(np.abs(self.u_face).max()), self.dx, self.scheme,
                                                float(np.abs(self.v_face).max()))})
        self.accuracy = {}
        self.counts = {"n_particles": self.n**2, "n_interior": self.n**2, "n_ghosts": 0,
                      "neighbours_min": 4, "neighbours_max": 4, "neighbours_mean": 4.0,
                      "dt_limit_monaghan_cleary": np.nan}

    def f(self, t, u, out):
        self.grid[:] = u.reshape(self.n, self.n)
        advection.periodic_advection_diffusion_rhs(self.grid, self.u_face, self.v_face, self.dx,
                                                   self.case.alpha, self.scheme, self.out)
        out[:] = self.out.ravel()
