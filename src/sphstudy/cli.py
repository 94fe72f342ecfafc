"""Command line: ``sphstudy run`` (one case to one netCDF file); the study subcommands join here.

Every ``Case`` parameter is an option, generated from the dataclass so a new parameter needs no
CLI code. Bad input (options, values, output paths) prints one line on stderr and exits with
status 2, before any computing; an output that fails while being written prints one line and
exits with status CANNOT_WRITE. In both cases no file is left behind.
"""
import argparse
import difflib
import os  # noqa: F401  (tests stand os.access in for a read-only folder through sphstudy.cli.os)
import re
import signal
import sys
from pathlib import Path

from .common import workers  # noqa: F401  (first: pins BLAS's threads before numpy loads BLAS)
from .running import batch
from .study import refine_optimum
from .cases.case import PARAMETERS, Case
from .cases.cost import threads_for, usable_cores
from .common.parameters import CaseError, Choice, Flag, Times, cli_option
from .common.signals import Terminated, catch_termination
from .common.workers import use_threads
from .study.figures import FIGURES, PAPER_FIGURES
from .files.netcdf import TEMP_MARK, CorruptFile
from .files.paths import BadOutput, CannotWrite, check_folder, check_output

# Exit status of a run that was refused (dt above the stability limit) or stopped as unstable.
FAILED = 3
# Exit status when an output cannot be written (full disk, permissions changed while running, ...).
CANNOT_WRITE = 4
# An option value that is a negative number (-1e3, -.5, -inf), not an option.
_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-inf$")


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors, negative numbers taken as option values, and a "did you
    mean" for an unknown option of a subcommand."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER  # argparse's own misses -1e3

    def error(self, message):
        self.exit(2, f"{self.prog}: {message} (see {self.prog} --help)\n")

    def parse_args(self, args=None, namespace=None):
        argv = sys.argv[1:] if args is None else list(args)
        args, extras = self.parse_known_args(argv, namespace)
        if extras:
            command = self._subcommands().get(getattr(args, "command", None), self)
            options = [o for action in command._actions for o in action.option_strings]
            flag = _flag_given_a_value(command, argv, extras[0])
            if flag:
                command.error(f"{flag} takes no value ({flag} {extras[0]}): write {flag} for true, "
                              f"--no-{flag[2:]} for false")
            unknown = extras[0].partition("=")[0]
            close = difflib.get_close_matches(unknown.replace("_", "-"), options, n=1)
            hint = f"; did you mean {close[0]}?" if close else ""
            command.error(f"unknown option {extras[0]}{hint}")
        return args

    def _subcommands(self):
        return next((action.choices for action in self._actions
                     if isinstance(action, argparse._SubParsersAction)), {})

def _flag_given_a_value(command, argv, extra):
    """The flag option (``--ghost``) just before ``extra`` in ``argv`` when ``extra`` reads as a
    truth value (``--ghost false``), else None."""
    if extra.lower() not in ("true", "false", "yes", "no", "0", "1", "on", "off"):
        return None
    flags = {o for action in command._actions if isinstance(action, argparse.BooleanOptionalAction)
             for o in action.option_strings if not o.startswith("--no-")}
    before = [argv[k - 1] for k in range(1, len(argv)) if argv[k] == extra]
    return next((b for b in before if b in flags), None)


def _threads(text):
    """--threads: 'auto' (None: ``cost.threads_for`` on this process's cores) or a whole number
    >= 1 (numba's thread count; more than it has are capped)."""
    if text == "auto":
        return None
    if not re.fullmatch(r"\+?\d+", text) or int(text) < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: must be 'auto' or a whole number >= 1")
    return int(text)


def _add_case_options(parser):
    """One option per Case parameter, from its declaration (``case.PARAMETERS``). An option not
    given is left out of the parsed arguments, so that the scene's and method's own defaults
    apply (``Case.default``)."""
    for name, declared in PARAMETERS.items():
        unit = f" [{declared.unit}]" if declared.unit else ""
        allowed = ("one of " if isinstance(declared.check, Choice) else "") + declared.check.allowed()
        text = (f"{declared.help}{unit}; {allowed} (default: {declared.shown_default}) unless the scene "
                "or method sets its own").replace("%", "%%")
        if isinstance(declared.check, Flag):
            parser.add_argument(cli_option(name), action=argparse.BooleanOptionalAction,
                                default=argparse.SUPPRESS, help=text)
        else:
            parser.add_argument(cli_option(name), type=_option_type(declared.check.parse),
                                nargs="+" if isinstance(declared.check, Times) else None,
                                default=argparse.SUPPRESS, help=text)


def _option_type(parse):
    """argparse's type from a check's ``parse``: its ValueError becomes argparse's one-line error."""

    def read(text):
        try:
            return parse(text)
        except ValueError as error:
            raise argparse.ArgumentTypeError(str(error)) from None

    read.__name__ = parse.__name__
    return read


def case_from_args(args):
    """The Case named by parsed options (raises CaseError for bad values)."""
    return Case(**{name: getattr(args, name) for name in PARAMETERS if hasattr(args, name)})


def summary(data):
    """One paragraph: the case, its errors at each output time and the time taken (``data``: the
    ``io.CaseData`` of a completed run)."""
    a = data.attrs
    lines = [
        f"{a['title']}: {a['n_particles']} particles ({a['n_ghosts']} ghosts, "
        f"{a['neighbours_mean']:.1f} neighbours each), {a['integrator']}, dt = {a['dt_used']:g} s "
        f"(exact limit {a['dt_limit']:.3g} s, Monaghan-Cleary {a['dt_limit_monaghan_cleary']:.3g} s)."
    ]
    errors = {name: data.data_vars[name][1] for name in ("centre_error", "max_abs_error", "rms_error")}
    for k, t in enumerate(data.coords["time"][1]):
        lines.append(
            f"  t = {t:g} s: centre error {errors['centre_error'][k]:+.4f} %, "
            f"max |error| {errors['max_abs_error'][k]:.4f} %, RMS {errors['rms_error'][k]:.4f} %"
        )
    lines.append(f"  build {a['build_seconds']:.3f} s, solve {a['solve_seconds']:.3f} s "
                 f"({a['n_steps']} steps).")
    return "\n".join(lines)


def _run(args):
    from .files.netcdf import write_case  # heavy imports only once the input is known to be good
    from .common.progress import Progress
    from .running.solver import RunFailure, solve

    case = case_from_args(args)
    output = args.output if args.output is not None else Path("results") / f"{case.name()}.nc"
    check_output("-o", output)
    output = Path(output)
    use_threads(threads_for(case, usable_cores()) if args.threads is None else args.threads)
    progress = Progress.for_terminal(args.quiet)
    try:
        data = solve(case, progress)
    except (KeyboardInterrupt, Terminated) as stop:
        return _stopped("run", stop, f" at t = {progress.t:g} s")
    except RunFailure as failure:
        print(f"sphstudy run: {case.name()}: {_cli_words(str(failure))}", file=sys.stderr)
        if not args.record_failure:
            return FAILED
        record = failure.record
        write_output(lambda: write_case(record, output), [output])
        print(f"  failure record written to {output}", file=sys.stderr)
        return 0
    write_output(lambda: write_case(data, output), [output])
    if not args.quiet:
        print(summary(data))
        print(f"  written to {output}")


def _reference(args):
    workers.end_with_starter()  # a job that computes in its own process: it ends with Snakemake
    from .running import reference  # heavy imports only once the input is known to be good
    from .cases.names import case_from_name

    case = case_from_name(args.name, allow_large=True)
    check_output("-o", args.output)
    if reference.reference_case(case) != case:
        raise CaseError(f"{args.name!r} is not a reference's name (the reference of that physics is "
                        f"{reference.reference_case(case).name()!r})")
    solved = reference.compute(case)
    write_output(lambda: reference.write(solved, args.output), [Path(args.output)])


def _cli_words(text):
    """A solver message with the options of allow_unstable and allow_large in place of the
    parameters' names (and their settings)."""
    text = re.sub(r"\ballow_large: true\b", cli_option("allow_large"), text)
    return re.sub(r"\ballow_unstable\b", cli_option("allow_unstable"), text)


def write_output(write, paths):
    """Call ``write()``, which writes ``paths`` (files, or a folder of files; atomically): an
    OSError (a full disk, no permission; ``io.atomic_path`` names the file) becomes CannotWrite, and
    the empty folders made for the outputs are removed again. An OSError about another file (one
    that ``write`` reads, e.g. a case file the contours draw) is CorruptFile, naming that file."""
    made = [folder for path in map(Path, paths) for folder in [path, *path.parents] if not folder.exists()]
    try:
        write()
    except OSError as error:
        for folder in sorted(set(made), key=lambda f: len(f.parts), reverse=True):
            if folder.is_dir() and not any(folder.iterdir()):
                folder.rmdir()
        if error.filename is not None and not _is_output(Path(error.filename), paths):
            raise CorruptFile(f"{error.filename}: cannot read it ({error.strerror or error})") from None
        message = str(error) if str(error).startswith("cannot write") else (
            f"cannot write {', '.join(map(str, paths))}: {error.strerror or error}")
        raise CannotWrite(message) from None


def _is_output(path, outputs):
    """Whether ``path`` is one of ``outputs``, in one (a folder), a folder made for one, or one's
    temporary file (``io.atomic_path``)."""
    return any(path == out or out in path.parents or path in out.parents
               or (path.parent == out.parent and path.name.startswith(out.name + TEMP_MARK))
               for out in map(Path, outputs))


def _table(args):
    from .study.configs import load_study
    from .study.grid_optimum import optimum_frame
    from .study.table import build_table, extra_table, write_table

    config = load_study(args.config)
    outputs = {"-o": args.output, "--csv": args.csv, "--optimum": args.optimum}
    for option, path in outputs.items():
        if path is not None:
            check_output(option, path)
    cases = args.cases if args.cases is not None else Path("results") / config.name / "cases"
    table = build_table(config, cases)
    extra = extra_table(config, cases)  # the cases listed beside a grid: in the CSV too
    write_output(lambda: write_table(table, args.output, csv=args.csv, optimum=args.optimum,
                                     extra=extra),
                 [path for path in outputs.values() if path is not None])
    print(f"{table.case.size} cases on {dict(table.case.sizes)}, written to {args.output}")
    if args.optimum:
        print(optimum_frame(table).to_string(index=False))


def _figures(args):
    from .study import drawing
    from .study.table import load_table

    names = PAPER_FIGURES if args.only is None else args.only
    check_folder("-o", args.output)
    if args.refined is not None:
        problem = refine_optimum.csv_problem(args.refined)
        if problem:
            print(f"sphstudy figures: --refined {args.refined}: {problem}", file=sys.stderr)
            return 2
    table = load_table(args.table)
    folder = Path(args.table) if Path(args.table).is_dir() else Path(args.table).parent
    cases = args.cases if args.cases is not None else folder / "cases"
    written = []
    write_output(lambda: written.extend(drawing.make_figures(table, names, cases, args.output,
                                                           args.refined)),
                 [args.output])
    for path in written:
        print(f"written {path}")


def _add_study_commands(sub):
    """The study subcommands: table, figures (the Snakefile's jobs besides the batches)."""
    table = sub.add_parser("table", help="gather a study's case files into its table (netCDF, CSV)")
    table.add_argument("config", help="study config (YAML, the format of params/study.yaml)")
    table.add_argument("--cases", help="folder of the case files (default: results/<study>/cases, "
                       "<study> the config's name)")
    table.add_argument("-o", "--output", required=True, help="netCDF table to write (errors.nc)")
    table.add_argument("--csv", help="also write the table's rows (one per case and time) to this CSV")
    table.add_argument("--optimum", help="also write the located optimum to this CSV")
    table.set_defaults(handler=_table)
    figures = sub.add_parser("figures", help="draw a study's figures from its table")
    figures.add_argument("table", help="the study table (errors.nc) or the folder holding it")
    figures.add_argument("--cases", help="folder of the case files (default: cases/ beside the table, "
                         "as results/<study>/ holds them)")
    figures.add_argument("-o", "--output", required=True, help="folder to write the figures to")
    figures.add_argument("--refined", help="the study's refined optimum (h_opt.csv of sphstudy "
                         "optimise), drawn on Fig. 3")
    figures.add_argument("--only", nargs="*", help=f"figures to draw, of {', '.join(FIGURES)} "
                         f"(default: {', '.join(PAPER_FIGURES)})")
    figures.set_defaults(handler=_figures)


def _info(args):
    """Print a case file's report (``case_report``); a file that fails its checksum or the table's
    checks is reported, then refused in one line."""
    from .study.case_report import report

    text, problem = report(Path(args.file))
    print(text)
    if problem is not None:
        raise problem


def _clean(args):
    """Remove (or with --dry-run list) the temporary files that interrupted writes left."""
    from .files.netcdf import leftovers

    if str(args.folder) == "":
        raise BadOutput("'': an empty path; give a folder (. for the current one)")
    if not Path(args.folder).is_dir():
        what = "no such folder" if not Path(args.folder).exists() else "is a file, not a folder"
        raise BadOutput(f"{args.folder}: {what}; give the folder to search (e.g. results)")
    found = leftovers(args.folder)
    for path in found:
        if not args.dry_run:
            path.unlink(missing_ok=True)
        print(f"{'would remove' if args.dry_run else 'removed'} {path}")
    print(f"{len(found)} leftover temporary files under {args.folder}"
          f"{' (none removed: --dry-run)' if args.dry_run and found else ''}")


def _add_file_commands(sub):
    """The subcommands about files: info (one file, readably), clean (leftovers of killed writes)."""
    info = sub.add_parser("info", help="print a case file's parameters, errors, status, provenance "
                          "and whether its fields match their checksum")
    info.add_argument("file", help="a case file (netCDF) written by sphstudy run")
    info.set_defaults(handler=_info)
    clean = sub.add_parser("clean", help="remove the temporary files that killed writes left "
                           f"(<file>{TEMP_MARK}<host>-<pid>-<random>, whose process is gone)")
    clean.add_argument("folder", nargs="?", default=".", help="folder searched, with its subfolders "
                       "(default: the current folder)")
    clean.add_argument("--dry-run", action="store_true", help="list them, remove nothing")
    clean.set_defaults(handler=_clean)


def parser():
    """The argument parser of ``sphstudy``."""
    from . import __version__

    top = _Parser(prog="sphstudy", description=__doc__.splitlines()[0])
    top.add_argument("--version", action="version", version=f"sphstudy {__version__}")
    sub = top.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run one case and write it to a netCDF file")
    _add_case_options(run)
    run.add_argument("-o", "--output", help="netCDF file to write (default: results/<case name>.nc)")
    run.add_argument("--threads", type=_threads, default=None, help="numba threads, or 'auto': "
                     "this machine's cores for a case whose steps are long enough to share, else "
                     "one (docs/speed.md; default: auto)")
    run.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    run.add_argument("--record-failure", action="store_true",
                     help="if the case is refused or unstable, write a failure record (status "
                          "attribute 'refused' / 'unstable') to the output and exit 0, for studies; "
                          f"otherwise such a case writes nothing and exits with status {FAILED}")
    run.set_defaults(handler=_run)
    reference = sub.add_parser("reference", help="compute the converged spectral reference of a scene "
                               "without a closed form (the cellular flow) and write it to a netCDF file")
    reference.add_argument("name", help="the reference's name: its spectral case's name (the "
                           "workflow's references/<name>.nc)")
    reference.add_argument("-o", "--output", required=True, help="netCDF file to write")
    reference.set_defaults(handler=_reference)
    _add_study_commands(sub)
    batch.add_command(sub)
    refine_optimum.add_command(sub)
    _add_file_commands(sub)
    return top


def main(argv=None):
    """Run ``sphstudy`` with ``argv``; the exit status (bad input: 2, printed in one line)."""
    try:
        args = parser().parse_args(argv)
    except SystemExit as stop:  # argparse: --help, or a bad option already printed
        return stop.code
    from .common.jit_cache import CacheUnwritable  # numba: once a command runs, not for --help

    catch_termination()
    try:
        return args.handler(args) or 0
    except CaseError as error:
        message = error.for_cli() if args.command == "run" else str(error)
        print(f"sphstudy {args.command}: {message}", file=sys.stderr)
        return 2
    except (BadOutput, CorruptFile) as error:
        print(f"sphstudy {args.command}: {error}", file=sys.stderr)
        return 2
    except (CannotWrite, CacheUnwritable) as error:
        print(f"sphstudy {args.command}: {error}", file=sys.stderr)
        return CANNOT_WRITE
    except (KeyboardInterrupt, Terminated) as stop:
        return _stopped(args.command, stop)


def _stopped(command, stop, where=""):
    """Report a run stopped by Ctrl-C, SIGTERM or SIGHUP (no file was written: writes are atomic);
    its exit status, 128 + the signal's number as a shell gives."""
    signum = stop.signum if isinstance(stop, Terminated) else signal.SIGINT
    what = "interrupted" if signum == signal.SIGINT else str(stop)
    outcome = getattr(stop, "outcome", "nothing written")  # a batch says which of its files it wrote
    print(f"sphstudy {command}: {what}{where}; {outcome}", file=sys.stderr)
    return 128 + signum
