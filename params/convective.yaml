# The convective plate (Rook, Yildiz & Dost 2007, Problem 2): snakemake -j2 --configfile params/convective.yaml
# Edges x = 0 and y = 0 insulated, x = L and y = H convective (hc = 0.1 W cm-2 K-1, k = 1 W cm-1 K-1,
# T_inf = 0 degC: Biot number 1). SPH with both Laplacians and the walls' images (without them
# nothing imposes these walls: Brookshaw's truncated sum is an insulated wall, the plate keeps its
# heat; the consistent Laplacian imposes nothing and is refused), every case at half its exact
# stability limit; FD (each wall's ghost-node rule) and Crank-Nicolson beside them:
# params/convective_speed.yaml. About half a minute on two cores.
name: convective
grid:
  laplacian: [brookshaw, consistent]
  n: [21, 41, 81]
  h_over_dx: [1.0, 1.28, 1.5, 2.0]
  ghost: [true]
fixed: {scene: convective_plate, integrator: euler, dt: auto, t_end: 8.0, times: [0.5, 1.0, 4.0, 8.0]}
figures: [fig3_error_vs_h, contours, speed_vs_error]
