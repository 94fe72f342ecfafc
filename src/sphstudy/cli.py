"""Command line: ``sphstudy run`` (one case to one netCDF file); the study subcommands join here.

Every ``Case`` parameter is an option, generated from the dataclass so a new parameter needs no
CLI code. Bad input prints one line on stderr and exits with status 2; no file is written.
"""
import argparse
import dataclasses
import sys
from pathlib import Path

from .case import UNITS, Case, CaseError
from .integrators import INTEGRATORS
from .kernels import KERNELS
from .operator import LAPLACIANS, METHODS
from .scenes import SCENES

# Exit status of a run that was refused (dt above the stability limit) or stopped as unstable.
FAILED = 3

_CHOICES = {"scene": SCENES, "method": METHODS, "kernel": KERNELS, "laplacian": LAPLACIANS,
            "integrator": INTEGRATORS}

_HELP = {
    "scene": "benchmark scene", "method": "spatial method (fd: five-point reference, needs --no-ghost)",
    "n": "particles along x (dx = L / (n - 1))",
    "h_over_dx": "smoothing length in units of dx", "ghost": "ghost (virtual) particles at the walls",
    "kernel": "smoothing kernel", "laplacian": "SPH Laplacian", "integrator": "time integrator",
    "dt": "time step, or 'auto'", "t_end": "end time", "times": "output times (t_end is always added)",
    "L": "plate length along x", "H": "plate height along y", "alpha": "thermal diffusivity",
    "Ti": "initial temperature", "Tb": "wall temperature",
    "dt_fraction": "with --dt auto, dt is this fraction of the exact stability limit",
    "allow_unstable": "run a dt above the exact stability limit instead of refusing it",
    "jitter": "random shift of interior particles, fraction of dx", "seed": "seed of the jitter",
}


def _number_or_auto(text):
    return text if text == "auto" else float(text)


# Options whose values are not of their default's type.
_PARSERS = {"dt": _number_or_auto}


def _add_case_options(parser):
    defaults = Case()
    for field in dataclasses.fields(Case):
        option = "--" + field.name.replace("_", "-")
        default = getattr(defaults, field.name)
        unit = f" [{UNITS[field.name]}]" if field.name in UNITS else ""
        choices = f", one of {', '.join(_CHOICES[field.name])}" if field.name in _CHOICES else ""
        text = f"{_HELP[field.name]}{unit}{choices} (default: %(default)s)"
        if isinstance(default, bool):
            parser.add_argument(option, action=argparse.BooleanOptionalAction, default=default, help=text)
        elif isinstance(default, tuple):
            parser.add_argument(option, type=float, nargs="+", default=None,
                                help=f"{_HELP[field.name]}{unit} (default: 1 4 8 up to t_end)")
        else:
            parser.add_argument(option, type=_PARSERS.get(field.name, type(default)), default=default,
                                help=text)


def case_from_args(args):
    """The Case named by parsed options (raises CaseError for bad values)."""
    return Case(**{f.name: getattr(args, f.name) for f in dataclasses.fields(Case)})


def summary(ds):
    """One paragraph: the case, its errors at each output time and the time taken."""
    a = ds.attrs
    lines = [
        f"{a['title']}: {a['n_particles']} particles ({a['n_ghosts']} ghosts, "
        f"{a['neighbours_mean']:.1f} neighbours each), {a['integrator']}, dt = {a['dt_used']:g} s "
        f"(exact limit {a['dt_limit']:.3g} s, Monaghan-Cleary {a['dt_limit_monaghan_cleary']:.3g} s)."
    ]
    for k, t in enumerate(ds.time.values):
        lines.append(
            f"  t = {t:g} s: centre error {ds.centre_error.values[k]:+.4f} %, "
            f"max |error| {ds.max_abs_error.values[k]:.4f} %, RMS {ds.rms_error.values[k]:.4f} %"
        )
    lines.append(f"  build {a['build_seconds']:.3f} s, solve {a['solve_seconds']:.3f} s "
                 f"({a['n_steps']} steps).")
    return "\n".join(lines)


def _run(args):
    from . import run_case, write_case  # heavy imports only once the input is known to be good
    from .solver import RunFailure
    import numba

    case = case_from_args(args)
    output = Path(args.output) if args.output else Path("results") / f"{case.name()}.nc"
    numba.set_num_threads(min(args.threads, numba.config.NUMBA_NUM_THREADS))
    try:
        ds = run_case(case)
    except RunFailure as failure:
        print(f"sphstudy run: {case.name()}: {failure}", file=sys.stderr)
        if not args.record_failure:
            return FAILED
        write_case(failure.record, output)
        print(f"  failure record written to {output}", file=sys.stderr)
        return 0
    write_case(ds, output)
    if not args.quiet:
        print(summary(ds))
        print(f"  written to {output}")


def parser():
    """The argument parser of ``sphstudy``."""
    top = argparse.ArgumentParser(prog="sphstudy", description=__doc__.splitlines()[0])
    sub = top.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run one case and write it to a netCDF file")
    _add_case_options(run)
    run.add_argument("-o", "--output", help="netCDF file to write (default: results/<case name>.nc)")
    run.add_argument("--threads", type=int, default=1, help="numba threads (default: 1)")
    run.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    run.add_argument("--record-failure", action="store_true",
                     help="if the case is refused or unstable, write a failure record (status "
                          "attribute 'refused' / 'unstable') to the output and exit 0, for studies; "
                          f"otherwise such a case writes nothing and exits with status {FAILED}")
    run.set_defaults(handler=_run)
    return top


def main(argv=None):
    args = parser().parse_args(argv)
    try:
        return args.handler(args) or 0
    except CaseError as error:
        print(f"sphstudy {args.command}: {error}", file=sys.stderr)
        return 2
