# The disk (radius R = 5 cm, at 100 degC, its circle held at 0 degC): snakemake -j2 --configfile params/disk.yaml
# SPH on the lattice sites inside the disk plus wall particles on the circle, with both Laplacians,
# with images through the circle and without, every case at half its exact stability limit; FD with
# the Shortley-Weller rule at the circle (second order; its short arms make it stiff, its explicit
# limit 4-19x smaller than on the plate) and Crank-Nicolson beside them: params/disk_speed.yaml.
name: disk
grid:
  laplacian: [brookshaw, consistent]
  n: [21, 41, 81]
  h_over_dx: [1.0, 1.28, 1.5, 2.0]
  ghost: [false, true]
fixed: {scene: disk, integrator: euler, dt: auto, t_end: 8.0, times: [1.0, 4.0, 8.0]}
figures: [fig3_error_vs_h, contours, speed_vs_error]
