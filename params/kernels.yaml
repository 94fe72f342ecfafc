# The optimum per kernel and Laplacian: snakemake -j2 --configfile params/kernels.yaml
# Every kernel (cubic spline, Wendland C2, quintic spline) with both Laplacians, with and without
# ghosts, at the paper's resolution; optimise refines each line's zero crossings and the minimum of
# its max error by root finding on real runs (results/kernels/h_opt.csv). RK4 at dt = 1 ms: its
# fourth-order time error is far under every space error, so each optimum is the space
# discretisation's; with Euler the consistent Laplacian's crossings were its time error's.
name: kernels
grid:
  kernel: [cubic_spline, wendland_c2, quintic_spline]
  laplacian: [brookshaw, consistent]
  h_over_dx: [0.8, 0.9, 1.0, 1.1, 1.2, 1.25, 1.3, 1.4, 1.5, 1.6, 1.8, 2.0]
  ghost: [false, true]
fixed:
  n: 41
  integrator: rk4
  dt: 0.001
  t_end: 8.0
  times: [1.0, 4.0, 8.0]
figures: [fig3_error_vs_h]
optimise: true
