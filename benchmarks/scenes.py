"""Speed against error on each scene: FD and SPH side by side in one process (issue 14).

Run:  python benchmarks/scenes.py [--quick] [--tiny --out-dir FOLDER]
Solves the cases of params/<scene>_speed.yaml for the convective plate and the disk (--quick: those
with n <= 41; --tiny: n <= 21, to t = 1 s) one after another, so their times are comparable, and prints per scene: the max
|error| and the centre error at t = 8 s (percent of Ti), the step taken, the stepping time and the
whole case's time (build, limits, dt rule, stepping), and whether the case is on the Pareto front
of stepping time against max |error| (no other case both faster and more accurate). Writes
docs/measured/scenes.md with host, date and commit.
"""
import argparse
from pathlib import Path

import numpy as np

import record  # the sibling module (this folder is on sys.path when run)
from sphstudy.study.configs import load_study
from sphstudy.running.solver import RunFailure, solve

PARAMS = Path(__file__).resolve().parents[1] / "params"
SCENE_CONFIGS = ("convective_speed", "disk_speed")
LARGEST = {"quick": 41, "tiny": 21}  # the largest n of a quick and a tiny run


def describe(case):
    """What distinguishes a case of a speed config: method, Laplacian, images, jitter."""
    if case.method != "sph":
        return case.method
    return (f"sph {case.laplacian}{' +images' if case.ghost else ''}"
            f"{f' jitter {case.jitter:g}' if case.jitter else ''}")


def rows(config, largest=None, tiny=False):
    """One dict per case of ``config`` (those of n <= ``largest``; to t = 1 s if ``tiny``): its
    description and measurements."""
    found = []
    for case in load_study(PARAMS / f"{config}.yaml").cases:
        if largest is not None and case.n > largest:
            continue
        if tiny:
            case = case.replace(t_end=1.0, times=(1.0,))
        try:
            data = solve(case)
        except RunFailure as failure:
            print(f"  {case.name()}: {failure}")
            continue
        final = {name: float(values[-1]) for name, (_, values, _) in data.data_vars.items()
                 if name in ("centre_error", "max_abs_error")}
        found.append({"what": describe(case), "integrator": case.integrator, "n": case.n,
                      "dt": data.attrs["dt_used"], **final, "solve_s": data.attrs["solve_seconds"],
                      "case_s": data.attrs["case_seconds"]})
    seconds = np.array([row["solve_s"] for row in found])
    error = np.array([row["max_abs_error"] for row in found])
    for row, s, e in zip(found, seconds, error):
        row["front"] = not np.any((seconds <= s) & (error <= e) & ((seconds < s) | (error < e)))
    return sorted(found, key=lambda row: row["max_abs_error"])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="only the cases with n <= 41")
    record.add_options(parser)
    args = record.parse(parser, argv)
    largest = LARGEST["tiny"] if args.tiny else LARGEST["quick"] if args.quick else None
    with record.recorded("scenes_quick" if args.quick else "scenes", args.out_dir, __file__, argv):
        for config in SCENE_CONFIGS:
            print(f"\n{config} (params/{config}.yaml), sorted by max |error| at t = 8 s; "
                  "front: on the Pareto front of stepping time against max |error|")
            print(f"{'method':<34} {'integrator':<15} {'n':>4} {'dt [s]':>9} {'max |e| %':>10} "
                  f"{'centre e %':>11} {'step s':>8} {'case s':>8}  front")
            for row in rows(config, largest, args.tiny):
                print(f"{row['what']:<34} {row['integrator']:<15} {row['n']:>4} {row['dt']:>9.3g} "
                      f"{row['max_abs_error']:>10.4f} {row['centre_error']:>+11.4f} {row['solve_s']:>8.3f} "
                      f"{row['case_s']:>8.2f}  {'yes' if row['front'] else ''}")


if __name__ == "__main__":
    main()
