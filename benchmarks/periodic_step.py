"""Cost of the right-hand sides of heat carried by the Taylor-Green cellular flow (sphstudy.motion.heat:
a box periodic in x and y, positions integrated, a displacement-triggered neighbour list).

Run:  python benchmarks/periodic_step.py [--repeats 21]
Scene: L = 20 cm, n = 128 (16,384 particles, dx = L / n), U0 = 1 cm/s, cubic spline, h/dx = 1.25,
alpha = 1e-3 cm^2/s; the lattice carried by the flow (RK4, dt = 0.1 s, Brookshaw) for T_FLOW s, so
that the positions are disordered. At those positions, side by side: one Brookshaw RHS, one
consistent RHS (the numba functions alone, positions and list given; the list at the default skin),
one rebuild of the list, one whole ``FlowHeat`` call (wrap, displacement check, Laplacian,
velocity), per particle and against Brookshaw; then one second of flow by RK4 at dt = 0.1 s (40
right-hand sides) for several skins. Medians of ``--repeats`` runs (a third of them for the runs),
taken in turns, wall and CPU (process) time: the VM's two cores are shared. Writes what it prints
to docs/measured/periodic_step.md under a line with host, date, commit and load.
"""
import argparse
import time

import numpy as np

from record import add_options, parse, recorded  # the sibling module (this folder is on sys.path when run)
from sphstudy.motion.disorder import disorder
from sphstudy.motion.flows import wrap_into
from sphstudy.motion.heat import brookshaw_rhs, consistent_rhs, FlowHeat
from sphstudy.motion.neighbour_lists import DEFAULT_SKIN, DisplacementList
from sphstudy.sph.kernels import KERNEL_FLAGS
from sphstudy.stepping.runge_kutta import runge_kutta

L, N, U0, H_OVER_DX, KERNEL, ALPHA = 20.0, 128, 1.0, 1.25, "cubic_spline", 1e-3
T_FLOW, DT = 5.0, 0.1
# --tiny: a 32 x 32 box and 2 repeats; its numbers measure nothing.
TINY_N, TINY_REPEATS = 32, 2


def timed(fns, repeats):
    """{name: (median wall s, median CPU s)} of ``repeats`` calls of each of ``fns`` (a dict), after
    one untimed call each; taken in turns, so that the others' load on the shared cores falls on
    every entry alike."""
    for fn in fns.values():
        fn()
    wall, cpu = ({name: [] for name in fns} for _ in range(2))
    for _ in range(repeats):
        for name, fn in fns.items():
            w, c = time.perf_counter(), time.process_time()
            fn()
            wall[name].append(time.perf_counter() - w)
            cpu[name].append(time.process_time() - c)
    return {name: (float(np.median(wall[name])), float(np.median(cpu[name]))) for name in fns}


def flow(n, laplacian="brookshaw", skin=None):
    dx = L / n
    return FlowHeat(laplacian, KERNEL, H_OVER_DX * dx, dx * dx, ALPHA, L, U0, n * n, skin)


def start(n):
    """The n x n lattice and a Gaussian spot as a FlowHeat state [T, x, y]."""
    i, j = np.meshgrid(np.arange(n), np.arange(n))
    x, y = i.ravel() * L / n, j.ravel() * L / n
    return np.concatenate([np.exp(-((x - 5.0) ** 2 + (y - 7.5) ** 2) / 2.0), x, y])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=21)
    add_options(parser)
    args = parse(parser, argv)
    n, repeats = (TINY_N, TINY_REPEATS) if args.tiny else (N, args.repeats)
    with recorded("periodic_step", args.out_dir, __file__, argv):
        measure(n, repeats)


def measure(n, repeats):
    """The tables: right-hand sides and a rebuild at n x n after T_FLOW of flow, then skins."""
    dx = L / n
    h = H_OVER_DX * dx
    heat = flow(n)
    state = runge_kutta("rk4", heat, start(n), 0.0, DT, [int(round(T_FLOW / DT))]).states[-1]
    T, x, y = heat.split(state)
    x, y = (wrap_into(v, L, np.empty(v.size)) for v in (x, y))
    listed = DisplacementList(heat.reach, None, L, L)
    pi, pj = listed.pairs(x, y)
    everyone, out = np.arange(x.size), np.empty(x.size)
    arguments = (KERNEL_FLAGS[KERNEL], h, dx * dx, ALPHA, L, everyone, out, L)
    singular = consistent_rhs(x, y, T, pi, pj, *arguments)
    measures = disorder(x, y, L, KERNEL, h, dx * dx)
    print(f"L = {L:g} cm, n = {n} ({x.size} particles), U0 = {U0:g} cm/s, {KERNEL}, h/dx = {H_OVER_DX}, "
          f"skin {DEFAULT_SKIN} reach unless said; positions after {T_FLOW:g} s of flow (RK4, dt = "
          f"{DT:g} s): spacing ratio {measures.spacing_ratio:.2f}, Brookshaw error on |r|^2 "
          f"{100 * measures.brookshaw_error:.1f} %, {singular} singular moment matrices; {pi.size} listed "
          f"pairs ({pi.size / x.size:.1f} a particle); medians of {repeats}\n")
    whole, rates = flow(n), np.empty(state.size)
    times = timed({"RHS Brookshaw": lambda: brookshaw_rhs(x, y, T, pi, pj, *arguments),
                   "RHS consistent": lambda: consistent_rhs(x, y, T, pi, pj, *arguments),
                   "rebuild": lambda: listed.rebuild(x, y),
                   "FlowHeat call, Brookshaw": lambda: whole(0.0, state, rates)}, repeats)
    targets = {"RHS Brookshaw": "<= 0.2 us / particle", "rebuild": "<= 2 RHS"}
    brookshaw = times["RHS Brookshaw"][1]
    print("| | wall ms | CPU ms | CPU us / particle | / Brookshaw (CPU) | target |")
    print("|---|---|---|---|---|---|")
    for name, t in times.items():
        print(f"| {name} | {1e3 * t[0]:.3f} | {1e3 * t[1]:.3f} | {1e6 * t[1] / x.size:.3f} "
              f"| {t[1] / brookshaw:.2f} | {targets.get(name, '')} |")
    steps = int(round(1.0 / DT))
    print(f"\n## One second of flow from there: RK4, dt = {DT:g} s ({steps} steps, {4 * steps} RHS), "
          "Brookshaw\n")
    print("| skin / reach | listed pairs | rebuilds | wall s | CPU s | CPU us / particle / RHS |")
    print("|---|---|---|---|---|---|")
    fractions = (0.2, 0.3, 0.4, 0.6)
    last = {}

    def run(fraction):
        last[fraction] = flow(n, skin=fraction * 2.0 * h)  # a new run, without a list
        runge_kutta("rk4", last[fraction], state, T_FLOW, DT, [steps])

    times = timed({f: (lambda f=f: run(f)) for f in fractions}, max(3, repeats // 3))
    for fraction, t in times.items():
        listed = last[fraction].neighbours
        rebuilds = listed.rebuilds  # of the last run (the pairs below, at the start's positions, add one)
        print(f"| {fraction:g} | {listed.pairs(x, y)[0].size} | {rebuilds} | {t[0]:.3f} | {t[1]:.3f} "
              f"| {1e6 * t[1] / (4 * steps * x.size):.3f} |")


if __name__ == "__main__":
    main()
