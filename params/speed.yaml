# Speed against error (issue 5): snakemake -j2 --configfile params/speed.yaml
# SPH (ghosts, the optimum h/dx = 1.28) and the five-point finite-difference reference on the same
# lattices, each stepped explicitly at the study's dt and with Crank-Nicolson at the largest dt
# (from 0.5, 0.25, 0.2, 0.125, 0.1, ...) whose time error at t = 8 s stays below the method's space
# error (measured against RK4 at dt = 0.0005 s, 0.00025 s at n = 81; README "Speed against error").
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
  - {n: 21, integrator: crank_nicolson, dt: 0.5, note: "time error 0.036 % < space error 0.18 %"}
  - {n: 41, integrator: crank_nicolson, dt: 0.25, note: "time error 0.0092 % < space error 0.32 %"}
  - {n: 81, integrator: crank_nicolson, dt: 0.125, note: "time error 0.0023 % < space error 0.36 %"}
  - {n: 41, h_over_dx: 1.0, ghost: false, integrator: euler, note: "conventional SPH (Rook et al.)"}
  - {n: 21, method: fd, ghost: false, integrator: euler}
  - {n: 41, method: fd, ghost: false, integrator: euler}
  - {n: 81, method: fd, ghost: false, integrator: euler}
  - {n: 161, method: fd, ghost: false, integrator: euler, dt: 0.0005, note: "Euler limit dx^2/4 = 0.00098 s"}
  - {n: 41, method: fd, ghost: false, integrator: crank_nicolson, dt: 0.2, note: "time error 0.0058 % < space error 0.0084 %"}
  - {n: 81, method: fd, ghost: false, integrator: crank_nicolson, dt: 0.1, note: "time error 0.0015 % < space error 0.0021 %"}
