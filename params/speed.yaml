# Speed against error: snakemake -j2 --configfile params/speed.yaml
# SPH (ghosts, the optimum h/dx = 1.28) and the five-point finite-difference reference on the same
# lattices, each stepped explicitly at the study's dt and with Crank-Nicolson at dt = accurate: the
# largest of 1, 0.5, 0.25, 0.2, 0.125, 0.1, ... s whose time error stays below the method's space
# error at every output time, found by each run (docs/speed.md, "Speed against error").
name: speed
fixed:
  h_over_dx: 1.28
  ghost: true
  dt: 0.001
  t_end: 8.0
  times: [1.0, 4.0, 8.0]
figures: [speed_vs_error]
cases:
  - {n: 21, integrator: euler}
  - {n: 41, integrator: euler}
  - {n: 81, integrator: euler}
  - {n: 21, integrator: crank_nicolson, dt: accurate}
  - {n: 41, integrator: crank_nicolson, dt: accurate}
  - {n: 81, integrator: crank_nicolson, dt: accurate}
  - {n: 41, h_over_dx: 1.0, ghost: false, integrator: euler, note: "conventional SPH (Rook et al.)"}
  - {n: 41, h_over_dx: 1.0, ghost: false, integrator: crank_nicolson, dt: accurate, note: "conventional SPH"}
  - {n: 21, method: fd, ghost: false, integrator: euler}
  - {n: 41, method: fd, ghost: false, integrator: euler}
  - {n: 81, method: fd, ghost: false, integrator: euler}
  - {n: 161, method: fd, ghost: false, integrator: euler, dt: 0.0005, note: "Euler limit dx^2/4 = 0.00098 s"}
  - {n: 21, method: fd, ghost: false, integrator: crank_nicolson, dt: accurate}
  - {n: 41, method: fd, ghost: false, integrator: crank_nicolson, dt: accurate}
  - {n: 81, method: fd, ghost: false, integrator: crank_nicolson, dt: accurate}
