"""Cost of the moving-particle right-hand sides (sphstudy.motion.heat) in plane Couette flow.

Run:  python benchmarks/moving_step.py [--repeats 7] [--tiny --out-dir FOLDER]
Scene: Lx = H = 20 cm, gamma = 1 s^-1, h/dx = 1.25, cubic spline, walls held at 1 and 0. At n = 81
(dx = 0.25, nx = 80): one Brookshaw RHS, one consistent RHS (the numba functions alone, positions
and list given), one rebuild of the displacement list, their ratios; the Brookshaw RHS at n = 81, 161, 321 and its
exponent in N (least squares of log time on log N); an RK4 run to strain 3 at dt = 0.05 / gamma
(60 steps, 240 calls of MovingHeat, positions and rebuilds included) for several skins, each
from a new list. Medians of
``--repeats`` runs, wall and CPU (process) time: the VM's two cores are shared. Writes what it
prints to docs/measured/moving_step.md under a line with host, date, commit and load. --tiny: n = 21
where it says 81, n = 21 and 41 where it says 81, 161, 321, one repeat.
"""
import argparse
import math
import time

import numpy as np

import record  # the sibling module (this folder is on sys.path when run)
from sphstudy.motion.heat import MovingHeat, RHS, ShearedRowsHeat
from sphstudy.motion.neighbour_lists import DEFAULT_SKIN, DisplacementList
from sphstudy.sph.kernels import SUPPORT_FACTORS
from sphstudy.scenes.couette import channel_particles

H = LX = 20.0
GAMMA, H_OVER_DX, KERNEL = 1.0, 1.25, "cubic_spline"


def timed(fn, repeats):
    """(median wall s, median CPU s) of ``repeats`` calls, after one untimed call."""
    fn()
    wall, cpu = [], []
    for _ in range(repeats):
        w, c = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - w)
        cpu.append(time.process_time() - c)
    return float(np.median(wall)), float(np.median(cpu))


def setup(n, laplacian="brookshaw", skin=None):
    """The channel of n rows and its right-hand side by the displacement list (``heat.MovingHeat``)."""
    sc = channel_particles(H, LX, n, GAMMA, SUPPORT_FACTORS[0] * H_OVER_DX * H / (n - 1))
    held = np.zeros(sc.motion.x0.size)
    held[sc.bottom] = 1.0
    heat = MovingHeat(sc.motion, sc.evolving, held, laplacian, KERNEL, H_OVER_DX * sc.dx, sc.volume,
                      1.0, skin)
    return sc, heat


def row_stencil(sc, laplacian="brookshaw"):
    """The same right-hand side by the weights once per row (``heat.ShearedRowsHeat``, the path
    the Couette cases take)."""
    held = np.zeros(sc.motion.x0.size)
    held[sc.bottom] = 1.0
    return ShearedRowsHeat(sc.motion, sc.nx, sc.evolving, held, laplacian, KERNEL,
                           H_OVER_DX * sc.dx, sc.volume, 1.0)


def new_list(heat):
    """A displacement list like ``heat``'s own, not yet built (as a new run starts)."""
    old = heat.neighbours
    return DisplacementList(old.reach, old.skin, old.Lx, old.Ly, old.needed)


def listed(heat, t=0.3):
    """The pairs of ``heat``'s list at the positions of time t."""
    return heat.neighbours.pairs(*heat.motion.positions(t))


def one_rhs(sc, heat, laplacian, t=0.3):
    x, y = sc.motion.positions(t)
    pi, pj = listed(heat, t)
    T = heat.T.copy()
    T[sc.evolving] = np.linspace(0.0, 1.0, sc.evolving.size)
    out = np.empty(sc.evolving.size)
    fn = RHS[laplacian]
    return lambda: fn(x, y, T, pi, pj, heat.flag, heat.h, heat.volume, heat.alpha, LX, sc.evolving, out)


def rk4(heat, n_evolving, strain=3.0, dt=0.05 / GAMMA):
    """Classical RK4 on f(t, u, out) from u = 0 to t = strain / gamma (the benchmark's own loop)."""
    u = np.zeros(n_evolving)
    k1, k2, k3, k4, w = (np.empty(n_evolving) for _ in range(5))
    steps = int(round(strain / GAMMA / dt))
    for s in range(steps):
        t = s * dt
        heat(t, u, k1)
        np.multiply(k1, 0.5 * dt, out=w)
        w += u
        heat(t + 0.5 * dt, w, k2)
        np.multiply(k2, 0.5 * dt, out=w)
        w += u
        heat(t + 0.5 * dt, w, k3)
        np.multiply(k3, dt, out=w)
        w += u
        heat(t + dt, w, k4)
        u += dt / 6.0 * (k1 + 2.0 * (k2 + k3) + k4)
    return u


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    record.add_options(parser)
    args = record.parse(parser, argv)
    with record.recorded("moving_step", args.out_dir, __file__, argv):
        measure(*((1, 21, (21, 41), 1) if args.tiny else (args.repeats, 81, (81, 161, 321), 3)))


def measure(repeats, first, sizes, fewest):
    """Print the tables: one RHS and the RK4 runs at n = ``first``, the cost against n over
    ``sizes``; medians of ``repeats`` runs, of half as many (at least ``fewest``) for RK4."""
    print(f"Lx = H = {H:g} cm, gamma = {GAMMA:g} s^-1, h/dx = {H_OVER_DX}, {KERNEL}, skin "
          f"{DEFAULT_SKIN} reach unless said; medians of {repeats}, ms (wall / CPU)\n")
    sc, heat = setup(first)
    b = timed(one_rhs(sc, heat, "brookshaw"), repeats)
    c = timed(one_rhs(sc, heat, "consistent"), repeats)
    at = sc.motion.positions(0.3)
    r = timed(lambda: heat.neighbours.rebuild(*at), repeats)
    pairs = listed(heat)[0].size
    print(f"## n = {first}: {sc.motion.x0.size} particles, {sc.evolving.size} evolving, {pairs} listed pairs\n")
    print("| | wall ms | CPU ms | / Brookshaw (CPU) | target |")
    print("|---|---|---|---|---|")
    print(f"| Brookshaw RHS | {1e3 * b[0]:.3f} | {1e3 * b[1]:.3f} | 1 | |")
    print(f"| consistent RHS | {1e3 * c[0]:.3f} | {1e3 * c[1]:.3f} | {c[1] / b[1]:.2f} | <= 5 |")
    print(f"| list rebuild | {1e3 * r[0]:.3f} | {1e3 * r[1]:.3f} | {r[1] / b[1]:.2f} | <= 2 |\n")
    print("## Brookshaw RHS against N\n")
    print("| n | particles N | listed pairs | wall ms | CPU ms | CPU ns / pair |")
    print("|---|---|---|---|---|---|")
    counted, cpu = [], []
    for n in sizes:
        sc_n, heat_n = setup(n)
        t = timed(one_rhs(sc_n, heat_n, "brookshaw"), repeats)
        p = listed(heat_n)[0].size
        counted.append(sc_n.motion.x0.size)
        cpu.append(t[1])
        print(f"| {n} | {sc_n.motion.x0.size} | {p} | {1e3 * t[0]:.3f} | {1e3 * t[1]:.3f} "
              f"| {1e9 * t[1] / p:.1f} |")
    exponent = np.polyfit(np.log(counted), np.log(cpu), 1)[0]
    print(f"\ncost exponent in N (CPU, least squares): {exponent:.2f}\n")
    print(f"## RK4 to strain 3, dt = 0.05 / gamma (60 steps, 240 RHS), n = {first}\n")
    print("| Laplacian | skin / reach | listed pairs | rebuilds | wall s | CPU s | target CPU |")
    print("|---|---|---|---|---|---|---|")
    for laplacian, skin in [("brookshaw", s) for s in (0.1, 0.2, 0.3, 0.4, 0.5)] + [("consistent", None)]:
        fraction = DEFAULT_SKIN if skin is None else skin
        sc, heat = setup(first, laplacian, fraction * SUPPORT_FACTORS[0] * H_OVER_DX * sc.dx)
        counts = []

        def run():
            heat.neighbours = new_list(heat)  # every run starts without a list, as a new run would
            rk4(heat, sc.evolving.size)
            counts.append(heat.neighbours.rebuilds)

        t = timed(run, max(fewest, repeats // 2))
        p = listed(heat)[0].size
        print(f"| {laplacian} | {fraction:g} | {p} | {counts[-1]} | {t[0]:.3f} | {t[1]:.3f} "
              f"| {'<= 0.1' if laplacian == 'brookshaw' else ''} |")
    print("\n## The row stencil (weights once per row; the Couette cases' path), measured beside it\n")
    print("| n | particles N | Brookshaw RHS CPU ms | / displacement list's | consistent RHS CPU ms | "
          "RK4 to strain 3, Brookshaw CPU s | consistent CPU s |")
    print("|---|---|---|---|---|---|---|")
    counted, costs = [], []
    for n in sizes:
        sc, heat = setup(n)
        u = np.linspace(0.0, 1.0, sc.evolving.size)
        out = np.empty(u.size)
        stencil, consistent = row_stencil(sc), row_stencil(sc, "consistent")
        general = timed(lambda: heat(0.3, u, out), repeats)[1]
        fast = timed(lambda: stencil(0.3, u, out), repeats)[1]
        slow = timed(lambda: consistent(0.3, u, out), repeats)[1]
        runs = [timed(lambda: rk4(f, sc.evolving.size), max(fewest, repeats // 2))[1] if n == first else math.nan
                for f in (stencil, consistent)]
        counted.append(sc.motion.x0.size)
        costs.append(fast)
        print(f"| {n} | {sc.motion.x0.size} | {1e3 * fast:.3f} | {fast / general:.2f} | {1e3 * slow:.3f} | "
              f"{runs[0]:.3f} | {runs[1]:.3f} |")
    exponent = np.polyfit(np.log(counted), np.log(costs), 1)[0]
    print(f"\nrow stencil's cost exponent in N (CPU, least squares): {exponent:.2f}")


if __name__ == "__main__":
    main()
