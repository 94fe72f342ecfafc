# Speed against error on the disk: snakemake -j2 --configfile params/disk_speed.yaml
# FD and SPH side by side (the SPH cases are params/disk.yaml's, so their files are shared): each
# method's Pareto front of solve time against max |error| at t = 8 s.
name: disk_speed
fixed: {scene: disk, integrator: euler, dt: auto, t_end: 8.0, times: [1.0, 4.0, 8.0]}
figures: [speed_vs_error]
cases:
  - {n: 21, h_over_dx: 1.28, ghost: true}
  - {n: 41, h_over_dx: 1.28, ghost: true}
  - {n: 81, h_over_dx: 1.28, ghost: true}
  - {n: 21, h_over_dx: 1.28, ghost: false, laplacian: consistent}
  - {n: 41, h_over_dx: 1.28, ghost: false, laplacian: consistent}
  - {n: 81, h_over_dx: 1.28, ghost: false, laplacian: consistent}
  - {n: 21, method: fd, ghost: false}
  - {n: 41, method: fd, ghost: false}
  - {n: 81, method: fd, ghost: false}
  - {n: 41, method: fd, ghost: false, integrator: crank_nicolson, dt: accurate}
  - {n: 81, method: fd, ghost: false, integrator: crank_nicolson, dt: accurate}
  - {n: 41, laplacian: consistent, h_over_dx: 1.28, ghost: false, integrator: crank_nicolson, dt: accurate}
  - {n: 81, laplacian: consistent, h_over_dx: 1.28, ghost: false, integrator: crank_nicolson, dt: accurate}
  - {n: 161, laplacian: consistent, h_over_dx: 1.28, ghost: false, note: "the consistent Laplacian at the finest n"}
  - {n: 41, laplacian: consistent, h_over_dx: 1.28, ghost: false, jitter: 0.2, note: "jittered particles"}
  - {n: 81, laplacian: consistent, h_over_dx: 1.28, ghost: false, jitter: 0.2, note: "jittered particles"}
