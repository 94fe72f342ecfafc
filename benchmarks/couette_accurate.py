"""dt = accurate on the Couette channel: the step the accuracy needs against dt = auto's strain cap.

Run:  python benchmarks/couette_accurate.py
Solves, side by side in this process, Lagrangian SPH (Brookshaw, h/dx 1.25, RK4) on the Couette
channel at Pe = 1000 to strain 3 (params/couette.yaml's settings) with dt = auto (at most 0.05 strain
a step) and dt = accurate (the largest halving of the stable step whose time error, by step
doubling, is at most 1 % of the space error), at n = 41, 81 and 161; writes
docs/measured/couette_accurate.md with host, date and commit: steps, max |error| at t_end (percent
of Ti - Tb), the accepted run's solve seconds and the whole search's, and the ratio of the errors.
Each case is solved once first (numba compiles or loads its loops) and then timed.
"""
import argparse
import time

from record import add_options, parse, recorded  # the sibling module (this folder is on sys.path when run)
from sphstudy.cases.case import Case
from sphstudy.running.solver import solve

SETTINGS = {"scene": "couette", "alpha": 0.001, "t_end": 3.0, "times": (0.5, 1.0, 1.5, 2.0, 2.5, 3.0),
            "integrator": "rk4", "h_over_dx": 1.25}


def measure(case, repeats):
    """(data of the fastest of ``repeats`` runs, its wall seconds)."""
    best = None
    for _ in range(repeats):
        start = time.perf_counter()
        data = solve(case)
        seconds = time.perf_counter() - start
        if best is None or seconds < best[1]:
            best = (data, seconds)
    return best


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_options(parser)
    args = parse(parser, argv)
    ns, repeats = ((21,), 1) if args.tiny else ((41, 81, 161), 3)
    with recorded("couette_accurate", args.out_dir, __file__, argv):
        print("Lagrangian SPH (Brookshaw, h/dx 1.25, RK4) on the Couette channel, Pe = 1000, to strain 3.")
        print("solve s: the stepping of the chosen run; case s: the whole case, dt = accurate's search "
              "included (fastest of the repeats).\n")
        print("| n | dt rule | dt (s) | steps | runs | max error at t_end [%] | solve s | case s |")
        print("|---|---|---|---|---|---|---|---|")
        for n in ns:
            errors = {}
            for rule in ("auto", "accurate"):
                case = Case(**SETTINGS, n=n, dt=rule)
                solve(case)  # compiled or loaded, limits cached
                data, seconds = measure(case, repeats)
                a = data.attrs
                errors[rule] = float(data.data_vars["max_abs_error"][1][-1])
                print(f"| {n} | {rule} | {a['dt_used']:g} | {a['n_steps']} | {a.get('dt_accurate_runs', 1)} | "
                      f"{errors[rule]:.5g} | {a['solve_seconds']:.3g} | {seconds:.3g} |")
            print(f"| {n} | accurate / auto error | | | | {errors['accurate'] / errors['auto']:.6f} | | |")


if __name__ == "__main__":
    main()
