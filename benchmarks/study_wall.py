"""Wall time of whole studies, measured side by side in one run; writes docs/measured/study_wall.md.

Run:  python benchmarks/study_wall.py [--repeats 3] [--baseline b077796] [--no-fine] [--tiny --out-dir FOLDER]

- The default study (`snakemake -j2 --forceall`, warm numba cache) with this checkout's batches,
  alternating with the same study at ``--baseline`` (the last commit with one job per case and the
  warm server), each in a fresh folder, after one untimed run of each that fills its cache.
- The same with an empty numba cache (NUMBA_CACHE_DIR set to a new folder), alternating with warm.
- The fine scan (params/fine.yaml, one run) and the default study: wall time against the sum of
  the cases' own times, to show how close a study comes to its compute.
- Planning and gathering the default study and params/couette.yaml (one run each, each step in a
  fresh process): `snakemake -n`, and the import and call of ``configs.load_study``, of
  ``load_runs`` and of ``load_table`` on the finished study.
- One `sphstudy run` of a Couette case (``COUETTE_RUN``) and of a plate case (``PLATE_RUN``), each
  after one untimed run (warm numba cache, stored limits): the process against the interpreter,
  `import sphstudy.cli` and its case_seconds.

--tiny: one round of a four-case study (``TINY_STUDY``), this checkout as its own baseline (no git
worktree), the "empty cache" runs on the warm cache, no fine scan; only that study planned and
gathered; the single runs at n = 21.
"""
import argparse
import datetime
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import record  # the sibling module (this folder is on sys.path when run)

ROOT = Path(__file__).resolve().parents[1]
TINY_STUDY = """name: tiny
grid: {n: [11], h_over_dx: [1.0, 1.3], ghost: [false, true]}
fixed: {dt: 0.01, t_end: 0.5, times: [0.5]}
"""
COUETTE = ROOT / "params" / "couette.yaml"
# A Couette case of params/couette.yaml (SPH, Brookshaw, Pe = 1000) at n = 41 (--tiny: 21).
COUETTE_RUN = ("run", "--scene", "couette", "--method", "sph", "--laplacian", "brookshaw", "--integrator",
               "rk4", "--h-over-dx", "1.25", "--alpha", "0.001", "--t-end", "3", "--times", "1", "2", "3",
               "--dt", "auto", "-q")
# The default plate case at n = 41 (--tiny: 21).
PLATE_RUN = ("run", "-q")
# Each step of planning and gathering in a fresh process: the seconds of its import, then its call.
PLAN = """import json, sys, time
start = time.perf_counter()
from sphstudy.study import configs
imported = time.perf_counter()
study = configs.load_study(sys.argv[1], schema=sys.argv[2])
print(json.dumps({"name": study.name, "cases": len(study.cases), "import": imported - start, "call": time.perf_counter() - imported}))
"""
GATHER = """import json, sys, time
from pathlib import Path
start = time.perf_counter()
from sphstudy import load_runs
imported = time.perf_counter()
load_runs(Path(sys.argv[1], "cases"))
runs = time.perf_counter()
from sphstudy import load_table
load_table(sys.argv[1])
print(json.dumps({"import": imported - start, "load_runs": runs - imported, "load_table": time.perf_counter() - runs}))
"""


def git(*args, cwd=ROOT):
    return subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True, check=True).stdout.strip()


def run_study(tree, folder, *args, cache=None):
    """Seconds of `snakemake -j2 --forceall` of ``tree``'s Snakefile in ``folder``."""
    env = {**os.environ, "PYTHONPATH": str(tree / "src")}
    env.pop("NUMBA_CACHE_DIR", None)
    if cache is not None:
        env["NUMBA_CACHE_DIR"] = str(cache)
    folder.mkdir(parents=True, exist_ok=True)
    command = [sys.executable, "-m", "snakemake", "-s", str(tree / "Snakefile"), "-j2", "--forceall",
               *args]
    start = time.perf_counter()
    result = subprocess.run(command, cwd=folder, env=env, capture_output=True, text=True)
    seconds = time.perf_counter() - start
    if result.returncode:
        raise RuntimeError(f"{' '.join(command)} failed in {folder}:\n{result.stderr[-2000:]}")
    return seconds


def process_seconds(*args, cwd=ROOT):
    """(wall seconds, stdout) of ``python *args`` with this checkout's package."""
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    start = time.perf_counter()
    result = subprocess.run([sys.executable, *args], cwd=cwd, env=env, capture_output=True, text=True)
    seconds = time.perf_counter() - start
    if result.returncode:
        raise RuntimeError(f"python {' '.join(args)} failed:\n{result.stderr[-2000:]}")
    return seconds, result.stdout


def plan_and_gather(folder, config, finished):
    """Seconds of planning ``config`` (`snakemake -n` in ``folder``; load_study) and of gathering
    the study finished in ``finished`` (load_runs, load_table), each step a fresh process."""
    dry_run = run_study(ROOT, folder, "-n", "--configfile", str(config))
    plan = json.loads(process_seconds("-c", PLAN, str(config), str(ROOT / "params" / "schema.yaml"))[1])
    gather = json.loads(process_seconds("-c", GATHER, str(finished / "results" / plan["name"]))[1])
    return {"dry_run": dry_run, "plan": plan, "gather": gather}


def single_run(folder, repeats, run, n):
    """Medians over ``repeats`` (after one untimed run) of the process of one `sphstudy` ``run``
    (its arguments) at ``n``, the bare interpreter's, `import sphstudy.cli`'s process, and the
    case's case_seconds and solve_seconds."""
    (folder / "timed").mkdir(parents=True, exist_ok=True)
    command = ("-m", "sphstudy", *run, "--n", str(n))
    process_seconds(*command, "-o", str(folder / "untimed.nc"))
    times = {"run": [], "python": [], "import": []}
    for k in range(repeats):
        times["run"].append(process_seconds(*command, "-o", str(folder / "timed" / f"{k}.nc"))[0])
        times["python"].append(process_seconds("-c", "pass")[0])
        times["import"].append(process_seconds("-c", "import sphstudy.cli")[0])
    sys.path.insert(0, str(ROOT / "src"))
    from sphstudy import load_runs

    runs = load_runs(folder / "timed").drop_duplicates("path")
    medians = {name: statistics.median(values) for name, values in times.items()}
    return {**medians, "n": n, "repeats": repeats, "case": runs["case_seconds"].median(),
            "solve": runs["solve_seconds"].median()}


def case_seconds(folder):
    """(sum of solve_seconds, sum of case_seconds, number of cases) of the case files in ``folder``."""
    sys.path.insert(0, str(ROOT / "src"))
    from sphstudy import load_runs

    (cases,) = (folder / "results").glob("*/cases")  # results/<study>/cases
    runs = load_runs(cases).drop_duplicates("case")
    whole = runs["case_seconds"].sum() if "case_seconds" in runs else float("nan")
    return runs["solve_seconds"].sum(), whole, len(runs)


def slurm_probe():
    """Seconds of `scontrol show config`, which the SLURM executor plugin runs whenever snakemake
    starts (its help text's default status command): a SLURM client without a controller waits
    its timeout; None where no SLURM client is installed (nothing is waited for)."""
    if shutil.which("scontrol") is None:
        return None
    start = time.perf_counter()
    try:
        subprocess.run(["scontrol", "show", "config"], capture_output=True, timeout=15)
    except subprocess.TimeoutExpired:
        pass
    return time.perf_counter() - start


def describe(values):
    return f"{statistics.median(values):.1f} s (runs: {', '.join(f'{v:.1f}' for v in values)})"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--baseline", default="b077796")
    parser.add_argument("--no-fine", action="store_true", help="skip the fine scan")
    record.add_options(parser)
    args = record.parse(parser, argv)
    scratch = Path(tempfile.mkdtemp(prefix="sphstudy-wall-"))
    study = ()
    if args.tiny:
        args.repeats, args.no_fine, base = 1, True, ROOT
        (scratch / "tiny.yaml").write_text(TINY_STUDY)
        study = ("--configfile", str(scratch / "tiny.yaml"))
    else:
        base = scratch / "baseline"
        git("worktree", "add", "--detach", str(base), args.baseline)
    load = [os.getloadavg()[0]]
    probe = slurm_probe()
    try:
        times = {"batches": [], "baseline": [], "cold": [], "warm": []}
        for name, tree in (("batches", ROOT), ("baseline", base)):  # fill each tree's numba cache
            run_study(tree, scratch / f"fill-{name}", *study)
        for k in range(args.repeats):
            for name, tree in (("batches", ROOT), ("baseline", base)):
                times[name].append(run_study(tree, scratch / f"{name}-{k}", *study))
            times["cold"].append(run_study(ROOT, scratch / f"cold-{k}", *study,
                                           cache=None if args.tiny else scratch / f"cache-{k}"))
            times["warm"].append(run_study(ROOT, scratch / f"warm-{k}", *study))
            load.append(os.getloadavg()[0])
        default_sums = case_seconds(scratch / "batches-0")
        fine = None
        if not args.no_fine:
            fine_wall = run_study(ROOT, scratch / "fine", "--configfile", str(ROOT / "params" / "fine.yaml"))
            fine = (fine_wall, *case_seconds(scratch / "fine"))
        default_config = scratch / "tiny.yaml" if args.tiny else ROOT / "params" / "study.yaml"
        plans = {"default": plan_and_gather(scratch / "plan-default", default_config, scratch / "batches-0")}
        couette = None
        if not args.tiny:
            couette_wall = run_study(ROOT, scratch / "couette", "--configfile", str(COUETTE))
            couette = (couette_wall, *case_seconds(scratch / "couette"))
            plans["couette"] = plan_and_gather(scratch / "plan-couette", COUETTE, scratch / "couette")
        single = {name: single_run(scratch / f"single-{name}", args.repeats, run, 21 if args.tiny else 41)
                  for name, run in (("couette", COUETTE_RUN), ("plate", PLATE_RUN))}
        load.append(os.getloadavg()[0])
    finally:
        if not args.tiny:
            git("worktree", "remove", "--force", str(base))
        shutil.rmtree(scratch, ignore_errors=True)

    ratio = statistics.median(times["batches"]) / statistics.median(times["baseline"])
    cold_extra = statistics.median(c - w for c, w in zip(times["cold"], times["warm"]))
    lines = [
        "# Whole-study wall time",
        "",
        f"Written by `python benchmarks/study_wall.py --repeats {args.repeats}{' --tiny' if args.tiny else ''}` on "
        f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, host {platform.node()} "
        f"({platform.machine()}, {os.cpu_count()} cores), commit {git('rev-parse', '--short', 'HEAD')}"
        f"{' (with uncommitted changes)' if git('status', '--porcelain', '--untracked-files=no') else ''}; "
        f"load average {', '.join(f'{v:.1f}' for v in load)} (before, then after each round).",
        "",
        "`snakemake -j2 --forceall`, default study (params/study.yaml), fresh folder each run:",
        "",
        "| run | wall |",
        "|---|---|",
        f"| batches, warm numba cache | {describe(times['batches'])} |",
        f"| one job per case with the warm server (commit {args.baseline}), warm cache | "
        f"{describe(times['baseline'])} |",
        f"| batches / served | {ratio:.2f} |",
        f"| batches, empty numba cache | {describe(times['cold'])} |",
        f"| batches, warm cache (alternating with the empty one) | {describe(times['warm'])} |",
        f"| empty cache minus warm, per pair | {cold_extra:.1f} s |",
        "",
        "How close a study comes to its compute (one run each; `solve_seconds` is the time stepping, "
        "`case_seconds` the whole case in its process: build, eigenvalues, stepping, exact series):",
        "",
        "| study | cases | wall | sum of solve_seconds | sum of case_seconds |",
        "|---|---|---|---|---|",
        f"| default | {default_sums[2]} | {statistics.median(times['batches']):.1f} s | "
        f"{default_sums[0]:.1f} s | {default_sums[1]:.1f} s |",
    ]
    if fine is not None:
        lines.append(f"| fine scan | {fine[3]} | {fine[0]:.1f} s | {fine[1]:.1f} s | {fine[2]:.1f} s |")
    if couette is not None:
        lines.append(f"| Couette (params/couette.yaml) | {couette[3]} | {couette[0]:.1f} s | {couette[1]:.1f} s | "
                     f"{couette[2]:.1f} s |")
    lines += [
        "",
        "Planning and gathering (one run each, every step a fresh process; `import`: the module's, "
        "then the call; the last load average above is after these):",
        "",
        "Every snakemake start (each study run above included) waits for the SLURM executor plugin's "
        "`scontrol show config`: " + ("no SLURM client here, no wait." if probe is None else
                                      f"{probe:.1f} s here (a SLURM client whose controller does not "
                                      "answer waits its timeout)."),
        "",
        "| study | cases | `snakemake -n` | import sphstudy.study.configs | load_study | import sphstudy.study.table "
        "| load_runs | load_table |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, t in plans.items():
        lines.append(f"| {name} | {t['plan']['cases']} | {t['dry_run']:.1f} s | {t['plan']['import']:.2f} s | "
                     f"{t['plan']['call']:.2f} s | {t['gather']['import']:.2f} s | "
                     f"{t['gather']['load_runs']:.2f} s | {t['gather']['load_table']:.2f} s |")
    channel, plate = single["couette"], single["plate"]

    def row(words, key, digits):
        return f"| {words} | {channel[key]:.{digits}f} | {plate[key]:.{digits}f} |"

    lines += [
        "",
        f"One `sphstudy` process each, median of {channel['repeats']} after one untimed run (warm numba "
        f"cache, stored stability limits): Couette `sphstudy {' '.join(COUETTE_RUN)} --n {channel['n']}`, "
        f"plate `sphstudy {' '.join(PLATE_RUN)} --n {plate['n']}`:",
        "",
        "| part | Couette, seconds | plate, seconds |",
        "|---|---|---|",
        row("the whole process", "run", 2),
        row("the interpreter alone (`python -c pass`)", "python", 2),
        row("`python -c \"import sphstudy.cli\"` (interpreter and the CLI's imports)", "import", 2),
        row("the case (its `case_seconds`)", "case", 3),
        row("of which stepping (`solve_seconds`)", "solve", 3),
        f"| the rest (the scene's own imports, loading numba's cache, writing the file) | "
        f"{channel['run'] - channel['import'] - channel['case']:.2f} | "
        f"{plate['run'] - plate['import'] - plate['case']:.2f} |",
    ]
    args.out_dir.mkdir(parents=True, exist_ok=True)
    (args.out_dir / "study_wall.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
