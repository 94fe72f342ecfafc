"""Cost and accuracy of the remedies for disordered particles (sphstudy.motion.remedies) in the Taylor-Green
cellular flow.

Run:  python benchmarks/remedies.py [--repeats 9]
Box L = 20 cm periodic both ways, U0 = 1 cm/s; n x n particles from the lattice, positions
integrated by RK4 of the velocity (dt = 0.02 s) to t; h/dx = 1.25, cubic spline.
1. Cost at n = 128 (16,384 particles, positions of t = 5 s): one remesh per scheme, one Fickian
   shift and one Brookshaw right-hand side (``heat.brookshaw_rhs``), both given the same pairs
   (``neighbour_lists.periodic_pairs``, periodic in x and y), and that pair search; CPU (process)
   time, the fastest of ``--repeats`` interleaved rounds (the VM's two cores are shared: the fastest
   is the least disturbed), and the ratio to the right-hand side (target <= 2).
2. The error one remesh adds: T = exp(-|x - c0|^2 / 2), c0 = (5, 7.5) cm, evaluated at the
   particles, remeshed, against the same T at the nodes (max |.|, of an amplitude 1), per scheme, at
   n = 64 and 128 and t = 0.1, 5, 10 s; beside it the largest deviation of a remeshed uniform field,
   the heat change sum dx^2 (T_nodes) - sum V T_particles, and the particles' largest stretch (the
   flow map's largest singular value, by centred differences over the labels).
3. Pure advection of that T with a remesh every m steps (n = 64, to t = 5 s), per scheme, against
   the exact T at the nodes.
4. Fickian shifting after every step instead of remeshing, n = 64 to t = 5 s: the spread of C, the
   spread of nearest-neighbour distances, and the carried T against the exact T (the Gaussian at
   each particle's position traced back to t = 0 by RK4), with and without the shift.
Writes what it prints to docs/measured/remedies.md under a line with host, date, commit and load.
"""
import argparse
import inspect
import time

import numpy as np
from scipy.spatial import cKDTree

from record import add_options, parse, recorded  # the sibling module (this folder is on sys.path when run)
from sphstudy.motion.flows import taylor_green
from sphstudy.motion.heat import brookshaw_rhs
from sphstudy.motion.neighbour_lists import periodic_pairs
from sphstudy.sph.compiled_kernels import kernel_arrays, kernel_w
from sphstudy.sph.kernels import KERNEL_FLAGS, SUPPORT_FACTORS
from sphstudy.motion import remedies as rm

L, U0, DT, H_OVER_DX, KERNEL = 20.0, 1.0, 0.02, 1.25, "cubic_spline"
FLAG = KERNEL_FLAGS[KERNEL]
C0 = (5.0, 7.5)
# (cost n, remesh error n's, their times s, run n, run t_end s); --tiny: 16 x 16 to a fraction of
# a second, one round; its numbers measure nothing.
SIZES = (128, (64, 128), (0.1, 5.0, 10.0), 64, 5.0)
TINY_SIZES, TINY_REPEATS = (16, (16,), (0.1, 0.3), 16, 0.2), 1


def lattice(n):
    i, j = np.meshgrid(np.arange(n), np.arange(n))
    return (i * L / n).ravel().astype(float), (j * L / n).ravel().astype(float)


def velocity(x, y):
    u, v = np.empty_like(x), np.empty_like(x)
    return taylor_green(x, y, U0, L, u, v)


def rk4_step(x, y, dt):
    k1 = velocity(x, y)
    k2 = velocity(x + 0.5 * dt * k1[0], y + 0.5 * dt * k1[1])
    k3 = velocity(x + 0.5 * dt * k2[0], y + 0.5 * dt * k2[1])
    k4 = velocity(x + dt * k3[0], y + dt * k3[1])
    return (x + dt / 6 * (k1[0] + 2 * (k2[0] + k3[0]) + k4[0]),
            y + dt / 6 * (k1[1] + 2 * (k2[1] + k3[1]) + k4[1]))


def advected(x, y, t, dt=DT):
    """Positions after time t (negative: backwards), unwrapped."""
    steps = int(round(abs(t) / dt))
    for _ in range(steps):
        x, y = rk4_step(x, y, np.sign(t) * dt)
    return x, y


def gaussian(x, y):
    return np.exp(-((x - C0[0])**2 + (y - C0[1])**2) / 2)


def largest_stretch(x, y, n):
    """The largest singular value of the flow map, by centred differences over the labels."""
    def derivative(A, axis):  # d A / d label along axis (1: i, 0: j); minimum image of the jumps
        d = np.roll(A, -1, axis) - np.roll(A, 1, axis)
        return ((d + L / 2) % L - L / 2) * n / (2 * L)

    X, Y = x.reshape(n, n), y.reshape(n, n)
    J = np.stack([np.stack([derivative(X, 1), derivative(X, 0)], -1),
                  np.stack([derivative(Y, 1), derivative(Y, 0)], -1)], -2)
    return float(np.linalg.svd(J, compute_uv=False).max())


def pairs_of(x, y, radius):
    p = cKDTree(np.c_[x, y], boxsize=(L, L)).query_pairs(radius, output_type="ndarray")
    p = p[np.lexsort((p[:, 1], p[:, 0]))]
    return p[:, 0].astype(np.int32), p[:, 1].astype(np.int32)


def fastest(functions, repeats):
    """CPU s of each function (a dict), the fastest of ``repeats`` interleaved rounds, after one
    untimed call of each."""
    for f in functions.values():
        f()
    best = dict.fromkeys(functions, np.inf)
    for _ in range(repeats):
        for name, f in functions.items():
            c = time.process_time()
            f()
            best[name] = min(best[name], time.process_time() - c)
    return best


def costs(n, repeats):
    dx = L / n
    h = H_OVER_DX * dx
    x, y = (v % L for v in advected(*lattice(n), 5.0))
    T = gaussian(x, y)
    reach = SUPPORT_FACTORS[FLAG] * h
    pi, pj = periodic_pairs(x, y, L, reach, Ly=L)
    out = np.empty(x.size)
    evolving = np.arange(x.size)
    functions = {f"remesh, {s}": (lambda s=s: rm.remesh(x, y, T, L, n, s)) for s in rm.REMESH_SCHEMES}
    functions["Fickian shift"] = lambda: rm.fickian_shift(x, y, T, pi, pj, FLAG, h, dx * dx, L)
    functions["Brookshaw RHS"] = lambda: brookshaw_rhs(x, y, T, pi, pj, FLAG, h, dx * dx, 1e-3, L,
                                                       evolving, out, L)
    functions["pair search (periodic_pairs)"] = lambda: periodic_pairs(x, y, L, reach, Ly=L)
    best = fastest(functions, repeats)
    rhs = best["Brookshaw RHS"]
    print(f"## Cost at n = {n} ({x.size} particles, t = 5 s, {pi.size} pairs within the support)\n")
    print(f"brookshaw_rhs{inspect.signature(brookshaw_rhs)}\n")
    print("| | CPU ms | / Brookshaw RHS | target |")
    print("|---|---|---|---|")
    for name, cost in best.items():
        target = "<= 2" if name.startswith(("remesh", "Fickian")) else ""
        print(f"| {name} | {1e3 * cost:.3f} | {cost / rhs:.2f} | {target} |")
    print()


def remesh_errors(ns, times):
    print("## The error one remesh adds (T = exp(-|x - c0|^2 / 2), amplitude 1)\n")
    print("| n | t s | largest stretch | scheme | max error | uniform field: max deviation | "
          "heat change | nodes left NaN |")
    print("|---|---|---|---|---|---|---|---|")
    for n in ns:
        xn, yn = lattice(n)
        exact = gaussian(xn, yn)
        x, y, t0 = xn, yn, 0.0
        for t in times:
            x, y = advected(x, y, t - t0)
            t0 = t
            xw, yw = x % L, y % L
            T = gaussian(x, y)
            stretch = largest_stretch(x, y, n)
            for scheme in rm.REMESH_SCHEMES:
                try:
                    out = rm.remesh(xw, yw, T, L, n, scheme)
                    uniform = rm.remesh(xw, yw, np.ones(x.size), L, n, scheme)
                except ValueError as error:
                    print(f"| {n} | {t:g} | {stretch:.2f} | {scheme} | {error} | | | |")
                    continue
                heat = (np.nansum(out) - T.sum()) * (L / n)**2
                print(f"| {n} | {t:g} | {stretch:.2f} | {scheme} | {np.nanmax(np.abs(out - exact)):.2e} | "
                      f"{np.nanmax(np.abs(uniform - 1)):.2e} | {heat:.1e} | {np.isnan(out).sum()} |")
    print()


def remeshed_runs(n, t_end):
    """Pure advection of the Gaussian (no diffusion) with a remesh every few steps, against the
    exact field at the nodes (the Gaussian at each node traced back to t = 0)."""
    print(f"## Advection with a remesh every m RK4 steps (dt = {DT} s), n = {n}, to t = {t_end:g} s: "
          "max error at the nodes\n")
    steps = int(round(t_end / DT))
    xn, yn = lattice(n)
    exact = gaussian(*advected(xn, yn, -t_end))
    every = (*(m for m in (1, 5, 25) if m < steps), steps)
    print("| scheme | " + " | ".join(f"m = {m} ({steps // m} remeshes)" for m in every) + " |")
    print("|---|" + "---|" * len(every))
    for scheme in rm.REMESH_SCHEMES:
        cells = []
        for m in every:
            T = gaussian(xn, yn)
            x, y = xn, yn
            try:
                for s in range(1, steps + 1):
                    x, y = rk4_step(x, y, DT)
                    if s % m == 0:
                        T = rm.remesh(x % L, y % L, T, L, n, scheme)
                        x, y = xn, yn
                cells.append(f"{np.abs(T - exact).max():.2e}")  # NaN shows as nan
            except ValueError as error:
                cells.append(str(error))
        print(f"| {scheme} | " + " | ".join(cells) + " |")
    print()


def minimum_image_distance(x, y, xs, ys):
    return np.hypot((xs - x + L / 2) % L - L / 2, (ys - y + L / 2) % L - L / 2)


def disorder(x, y, h, volume):
    """(standard deviation of C, of nearest-neighbour distance / its mean, largest / smallest)."""
    pi, pj = pairs_of(x, y, SUPPORT_FACTORS[FLAG] * h)
    d = minimum_image_distance(x[pi], y[pi], x[pj], y[pj])
    w = volume * kernel_arrays(FLAG, d, h)[0]
    c = np.full(x.size, volume * kernel_w(FLAG, 0.0, h))
    np.add.at(c, pi, w)
    np.add.at(c, pj, w)
    near = cKDTree(np.c_[x, y], boxsize=(L, L)).query(np.c_[x, y], k=2)[0][:, 1]
    return c.std(), near.std() / near.mean(), near.max() / near.min()


def shifting(n, t_end):
    dx = L / n
    h = H_OVER_DX * dx
    volume = dx * dx
    print(f"## Fickian shift after every RK4 step (dt = {DT} s), n = {n}, to t = {t_end:g} s "
          f"(coefficient {rm.DEFAULT_SHIFT_COEFFICIENT} h^2, no limit)\n")
    print("| particles | spread of C | spread of neighbour distance | largest / smallest | "
          "max error of carried T | max shift / dx |")
    print("|---|---|---|---|---|---|")
    x0, y0 = lattice(n)
    print(f"| lattice (t = 0) | {' | '.join(f'{v:.3g}' for v in disorder(x0, y0, h, volume))} | 0 | 0 |")
    for shifted in (False, True):
        x, y, T = x0.copy(), y0.copy(), gaussian(x0, y0)
        largest = 0.0
        for _ in range(int(round(t_end / DT))):
            x, y = (v % L for v in rk4_step(x, y, DT))
            if shifted:
                xs, ys, T = rm.fickian_shift(x, y, T, *pairs_of(x, y, SUPPORT_FACTORS[FLAG] * h), FLAG,
                                             h, volume, L)
                largest = max(largest, minimum_image_distance(x, y, xs, ys).max())
                x, y = xs, ys
        origin = advected(x, y, -t_end)
        error = np.abs(T - gaussian(*origin)).max()
        name = "shifted every step" if shifted else "advected only"
        print(f"| {name} | {' | '.join(f'{v:.3g}' for v in disorder(x, y, h, volume))} | {error:.2e} | "
              f"{largest / dx:.3f} |")
    print()


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=9)
    add_options(parser)
    args = parse(parser, argv)
    sizes, repeats = (TINY_SIZES, TINY_REPEATS) if args.tiny else (SIZES, args.repeats)
    with recorded("remedies", args.out_dir, __file__, argv):
        measure(repeats, *sizes)


def measure(repeats, cost_n, remesh_ns, remesh_times, run_n, t_end):
    """The four tables: costs at cost_n, one remesh's error, remeshed runs and shifting at run_n."""
    print(f"L = {L:g} cm, U0 = {U0:g} cm/s, RK4 positions dt = {DT} s, h/dx = {H_OVER_DX}, {KERNEL}; "
          f"remesh default: {rm.remesh.__defaults__[0]!r}\n")
    costs(cost_n, repeats)
    remesh_errors(remesh_ns, remesh_times)
    remeshed_runs(run_n, t_end)
    shifting(run_n, t_end)


if __name__ == "__main__":
    main()
