"""The spectral reference of the cellular scene (sphstudy.methods.spectral): its resolution, its
self-convergence and its cost at the scene's defaults.

Run:  python benchmarks/spectral.py
Scene: L = 20 cm, U0 = 1 cm/s, sigma0 = 1 cm, c0 = (5, 7.5) cm, unit spot (A = 1); Pe 1000
(alpha 1e-3, outputs 5, 10, 20 s) and Pe 1e4 (alpha 1e-4, outputs 5, 10 s). Each case is solved
once at the N ``resolution`` gives for its last output (and the default dt); the differences are
max |.| over 16,384 random points (seed 0), in units of A:
- space: T_N against T_2N at the same dt; for Pe 1e4 (N = 2048) the 2N solve (4096 modes a side,
  four times the work of the reference at the same dt) is too slow for this shared machine, so
  T_N/2 against T_N is measured instead (the error of the coarser solution: a bound on T_N's);
- time: T_dt against T_dt/2 for Pe 1000; T_dt against T_2dt for both (converged_error's check,
  the error of T_2dt, about 16 times T_dt's for RK4; Pe 1e4 has this one only, for the time).
The seconds: the reference's solve (wall and CPU), and evaluate at the 16,384 points per output
(with the modes it keeps and the sum it drops). One row per output time, printed as each case
ends. Writes what it prints to docs/measured/spectral.md under a line with host, date, commit and
load.
"""
import argparse
import time

import numpy as np

from record import add_options, parse, recorded  # the sibling module (this folder is on sys.path when run)
from sphstudy.methods import spectral as sp
from sphstudy.methods import spectral_rules as rules

L, U0, SIGMA0, C0X, C0Y = 20.0, 1.0, 1.0, 5.0, 7.5
CASES = (("1000", 1e-3, (5.0, 10.0, 20.0), "2N", True), ("1e4", 1e-4, (5.0, 10.0), "N/2", False))
POINTS = 16_384
# --tiny: one cheap case (Pe 10 to 1 s) at a few points; its numbers measure nothing.
TINY_CASES, TINY_POINTS = (("10", 0.1, (0.5, 1.0), "2N", True),), 256


def timed(fn):
    """(result, wall s, CPU s) of one call."""
    wall, cpu = time.perf_counter(), time.process_time()
    result = fn()
    return result, time.perf_counter() - wall, time.process_time() - cpu


def values(solution, x, y):
    return [sp.evaluate(solution, k, x, y) for k in range(solution.times.size)]


def difference(a, b):
    return [float(np.max(np.abs(u - v))) for u, v in zip(a, b)]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_options(parser)
    args = parse(parser, argv)
    cases, points = (TINY_CASES, TINY_POINTS) if args.tiny else (CASES, POINTS)
    with recorded("spectral", args.out_dir, __file__, argv):
        measure(cases, points)


def measure(cases, points):
    """The table: each case's resolution, self-convergence and seconds at ``points`` random points."""
    rng = np.random.default_rng(0)
    x, y = rng.uniform(0.0, L, points), rng.uniform(0.0, L, points)
    print(f"L = {L:g} cm, U0 = {U0:g} cm/s, sigma0 = {SIGMA0:g} cm, c0 = ({C0X:g}, {C0Y:g}) cm, unit spot; "
          f"CFL {rules.CFL:g}, TAIL {rules.TAIL:g}, EVAL_TOL {sp.EVAL_TOL:g}; differences: max over {points} "
          "random points, units of A\n")
    sp.solve(L, U0, 1.0, SIGMA0, C0X, C0Y, 64, [1.0])  # loads the compiled loops before any timing
    print("N(t): ``resolution`` for that output time alone; N: the solve's (for the last output). space: "
          "max |T_N - T_2N| (2N) or |T_N/2 - T_N| (N/2) at the same dt; dt/2: max |T_dt - T_dt/2|; "
          "2dt: max |T_dt - T_2dt|; tail: sum of |coefficients| beyond N/4 (what N/2 modes would drop); "
          "solve: the reference's wall (CPU) seconds to the last output, all outputs; evaluate: wall "
          "(CPU) seconds of one output at the points; kept: the modes evaluate sums; dropped: the "
          "|coefficient| sum it leaves out (bounds its error).\n")
    print("| Pe | t s | N(t) | N | dt s | steps to t | space | dt/2 | 2dt | tail | solve s | evaluate s "
          "| kept | dropped |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for pe, alpha, times, space_check, half_step in cases:
        N, _ = rules.resolution(L, U0, alpha, SIGMA0, times[-1])
        args = (L, U0, alpha, SIGMA0, C0X, C0Y)
        reference, wall, cpu = timed(lambda: sp.solve(*args, N, times))
        dt = reference.dt
        evaluated = [timed(lambda k=k: sp.evaluate(reference, k, x, y)) for k in range(len(times))]
        T = [v for v, _, _ in evaluated]
        other_N = 2 * N if space_check == "2N" else N // 2
        space = difference(T, values(sp.solve(*args, other_N, times, dt), x, y))
        double = difference(T, values(sp.solve(*args, N, times, 2.0 * dt), x, y))
        half = difference(T, values(sp.solve(*args, N, times, dt / 2.0), x, y)) if half_step else None
        for k, t in enumerate(times):
            m_lo, m_hi, n_hi, dropped = sp.truncation(reference, k)
            half_text = f"{half[k]:.2e}" if half else "(not run)"
            print(f"| {pe} | {t:g} | {rules.resolution(L, U0, alpha, SIGMA0, t)[0]} | {N} | {dt:.4g} "
                  f"| {round(t / dt)} | {space_check}: {space[k]:.2e} | {half_text} | {double[k]:.2e} "
                  f"| {sp.spectral_tail(reference, k):.2e} | {wall:.1f} ({cpu:.1f}) "
                  f"| {evaluated[k][1]:.2f} ({evaluated[k][2]:.2f}) | {(m_hi - m_lo + 1) * (n_hi + 1)} "
                  f"| {dropped:.1e} |", flush=True)


if __name__ == "__main__":
    main()
