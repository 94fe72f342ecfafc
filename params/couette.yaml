# Heat carried by plane Couette flow (docs/moving.md): snakemake -j2 --configfile params/couette.yaml
# Lagrangian SPH (Brookshaw at h/dx 1.25, the consistent Laplacian) against the grid schemes a CFD
# user would pick (MUSCL-MC, WENO5-JS, and the grid sheared with the flow), at n = 41, 81, 161 and
# Pe = gamma sigma0^2 / alpha = 10, 100, 1000, 1e4 (alpha 0.1 .. 1e-4 at gamma = 1) and Pe = 0
# (gamma = 0), to strain 3; benchmarks/couette.py solves the same cases side by side.
name: couette
fixed: {scene: couette, t_end: 3.0, times: [0.5, 1.0, 1.5, 2.0, 2.5, 3.0], dt: auto}
grids:
  - {method: [sph], laplacian: [brookshaw, consistent], integrator: [rk4], h_over_dx: [1.25],
     n: [41, 81, 161], alpha: [0.1, 0.01, 0.001, 0.0001]}
  - {method: [sph], laplacian: [brookshaw, consistent], integrator: [rk4], h_over_dx: [1.25],
     n: [41, 81, 161], alpha: [0.001], gamma: [0.0]}
  - {method: [fd], ghost: [false], advection: [muscl, weno5, comoving], integrator: [ssp_rk3],
     n: [41, 81, 161], alpha: [0.1, 0.01, 0.001, 0.0001]}
  - {method: [fd], ghost: [false], advection: [muscl, weno5, comoving], integrator: [ssp_rk3],
     n: [41, 81, 161], alpha: [0.001], gamma: [0.0]}
figures: [error_vs_peclet, error_vs_time, speed_vs_error]
