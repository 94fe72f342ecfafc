# A smoothing length that varies in space (docs/study.md, "A smoothing length that varies in
# space"): h_wall_ratio h at the walls, h_over_dx dx from h_blend dx inside on (smoothing.py), against
# the constant h (h_wall_ratio = 1, the paper's), with and without ghosts, at n = 41 and 81.
# Run: snakemake -j2 --configfile params/varying_h.yaml (about 3 minutes on 2 cores).
# The constant h is listed under cases: at h_wall_ratio = 1 the blend changes nothing, so h_blend
# must keep its default there and the constant cases cannot be part of the grid's product. The
# table is therefore a list of cases (dimension case): speed against error is its figure; read
# the rest with pandas (docs/study.md).
name: varying_h
grid:
  n: [41, 81]
  h_over_dx: [1.0, 1.05, 1.1, 1.2, 1.25, 1.28, 1.3, 1.4]
  h_wall_ratio: [0.8, 0.9, 1.1, 1.25, 1.5]
  h_blend: [2.0, 4.0, 8.0]
  ghost: [false, true]
fixed:
  integrator: euler
  dt: 0.001
  t_end: 8.0
  times: [1.0, 4.0, 8.0]
figures: [speed_vs_error]
cases:
  - {n: 41, h_over_dx: 1.0, ghost: false}
  - {n: 41, h_over_dx: 1.05, ghost: false}
  - {n: 41, h_over_dx: 1.1, ghost: false}
  - {n: 41, h_over_dx: 1.2, ghost: false}
  - {n: 41, h_over_dx: 1.25, ghost: false}
  - {n: 41, h_over_dx: 1.28, ghost: false}
  - {n: 41, h_over_dx: 1.3, ghost: false}
  - {n: 41, h_over_dx: 1.4, ghost: false}
  - {n: 41, h_over_dx: 1.0, ghost: true}
  - {n: 41, h_over_dx: 1.05, ghost: true}
  - {n: 41, h_over_dx: 1.1, ghost: true}
  - {n: 41, h_over_dx: 1.2, ghost: true}
  - {n: 41, h_over_dx: 1.25, ghost: true}
  - {n: 41, h_over_dx: 1.28, ghost: true}
  - {n: 41, h_over_dx: 1.3, ghost: true}
  - {n: 41, h_over_dx: 1.4, ghost: true}
  - {n: 81, h_over_dx: 1.0, ghost: false}
  - {n: 81, h_over_dx: 1.05, ghost: false}
  - {n: 81, h_over_dx: 1.1, ghost: false}
  - {n: 81, h_over_dx: 1.2, ghost: false}
  - {n: 81, h_over_dx: 1.25, ghost: false}
  - {n: 81, h_over_dx: 1.28, ghost: false}
  - {n: 81, h_over_dx: 1.3, ghost: false}
  - {n: 81, h_over_dx: 1.4, ghost: false}
  - {n: 81, h_over_dx: 1.0, ghost: true}
  - {n: 81, h_over_dx: 1.05, ghost: true}
  - {n: 81, h_over_dx: 1.1, ghost: true}
  - {n: 81, h_over_dx: 1.2, ghost: true}
  - {n: 81, h_over_dx: 1.25, ghost: true}
  - {n: 81, h_over_dx: 1.28, ghost: true}
  - {n: 81, h_over_dx: 1.3, ghost: true}
  - {n: 81, h_over_dx: 1.4, ghost: true}
