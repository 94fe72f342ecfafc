# Does the paper's h/dx optimum survive motion? (docs/moving.md): Brookshaw's SPH on the Couette
# scene over h/dx at Pe = 1000, beside the fixed plate's Fig. 3 (params/study.yaml). The spot never
# reaches the plates, so the rows outside them (ghost) change nothing here: only ghost: true is run.
# snakemake -j2 --configfile params/couette_h.yaml
name: couette_h
grid:
  n: [41, 81]
  h_over_dx: {start: 0.6, stop: 1.8, step: 0.05}
fixed: {scene: couette, laplacian: brookshaw, integrator: rk4, dt: auto, t_end: 3.0, alpha: 0.001,
        times: [1.0, 2.0, 3.0]}
figures: [fig3_error_vs_h, speed_vs_error]
