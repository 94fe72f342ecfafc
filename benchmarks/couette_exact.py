"""What the Couette scene's exact solution neglects, at the scene's defaults.

Run:  python benchmarks/couette_exact.py [--out-dir FOLDER]
Prints, and writes to docs/measured/couette_exact.md with host, date and commit: the overlap of
neighbouring periodic images at strain 1, 2, 3 (what leaving them out would make an error floor
of), the images summed, and the wall term (the unbounded solution's largest value on the plates up
to t_end = 3 s, relative to the amplitude) across the Peclet numbers, against the scene's refusal
threshold. Formulas, well under a second: --tiny is the same run.
"""
import argparse
import math

import record  # the sibling module (this folder is on sys.path when run)
from sphstudy import Case
from sphstudy.scenes import couette_exact as exact
from sphstudy.scenes import SCENES
from sphstudy.scenes.couette import WALL_TOLERANCE

CASE = Case(scene="couette", alpha=1e-3, t_end=3.0)  # the study's defaults: Pe = 1000, strain 3
HEIGHT = SCENES["couette"].centre_height(CASE)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    record.add_options(parser)
    args = record.parse(parser, argv)
    with record.recorded("couette_exact", args.out_dir, __file__, argv):
        print("## Periodic images at the defaults (Pe = 1000)\n")
        print("| strain | overlap of the neighbouring image (of the amplitude) | images summed each side |")
        print("|---|---|---|")
        for t in (1.0, 2.0, 3.0):
            sxx, sxy, syy = (float(v) for v in exact.covariance(t, CASE.gamma, CASE.alpha, CASE.sigma0))
            amp = CASE.sigma0**2 / math.sqrt(sxx * syy - sxy**2)
            overlap = amp * math.exp(-0.5 * (CASE.Lx / 2) ** 2 / sxx)
            count = exact.image_count(t, CASE.gamma, CASE.alpha, CASE.sigma0, CASE.Lx)
            print(f"| {t:g} | {overlap:.3g} | {count} |")
        print(f"\n## Wall term to t_end = 3 s (refused above {WALL_TOLERANCE:g})\n")
        print("| Pe | alpha (cm2 s-1) | wall term | refused |")
        print("|---|---|---|---|")
        for alpha in (0.1, 0.03, 0.01, 0.003, 0.001, 0.0001):
            wall = exact.wall_term(CASE.t_end, CASE.gamma, alpha, CASE.sigma0, HEIGHT, CASE.Lx, CASE.gap)
            pe = exact.peclet(CASE.gamma, CASE.sigma0, alpha)
            print(f"| {pe:g} | {alpha:g} | {wall:.2g} | {'yes' if wall > WALL_TOLERANCE else 'no'} |")


if __name__ == "__main__":
    main()
