"""Write tests/reference/plate_n21.csv: the default study's centre errors at n = 21, pinned.

Run:  PYTHONPATH=src python tests/reference/make_plate_n21.py

Every (h_over_dx, ghost) of params/study.yaml's grid at n = 21 with its fixed parameters (Euler,
dt = 1 ms, t_end = 8 s, output times 1, 4, 8 s), run through ``sphstudy.running.solver.run_case``: one row
per case and output time, the signed centre error in percent of Ti written with 17 significant
digits, under a header naming the commit and the date. tests/test_reference.py compares a fresh run
with it. Rerun this only on purpose (a change of the method that is meant to move the numbers), and
say why in the commit.
"""
import csv
import datetime
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
OUT = HERE / "plate_n21.csv"
COLUMNS = ["h_over_dx", "ghost", "time", "centre_error"]


def study_cases():
    """The cases of the reference: params/study.yaml's grid and fixed parameters at n = 21."""
    import yaml

    from sphstudy.cases.case import Case

    config = yaml.safe_load((ROOT / "params" / "study.yaml").read_text())
    return [Case(n=21, h_over_dx=h, ghost=ghost, **config["fixed"])
            for h in config["grid"]["h_over_dx"] for ghost in config["grid"]["ghost"]]


def rows(cases):
    """(h_over_dx, ghost, time, centre_error) of every case and output time, from real runs."""
    from sphstudy.running.solver import run_case

    out = []
    for case in cases:
        data = run_case(case)
        for t, error in zip(data["time"].values, data["centre_error"].values):
            out.append((case.h_over_dx, case.ghost, float(t), float(error)))
    return out


def read(path=OUT):
    """The stored rows, as (h_over_dx, ghost, time) -> centre_error."""
    lines = [line for line in path.read_text().splitlines() if not line.startswith("#")]
    return {(float(r["h_over_dx"]), r["ghost"] == "True", float(r["time"])): float(r["centre_error"])
            for r in csv.DictReader(lines)}


def main():
    commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    date = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    found = rows(study_cases())
    with OUT.open("w", newline="") as handle:
        handle.write(f"# centre error (percent of Ti) of params/study.yaml's grid at n = 21; written by "
                     f"tests/reference/make_plate_n21.py at commit {commit or 'unknown'}, {date}\n")
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(COLUMNS)
        for h, ghost, t, error in found:
            writer.writerow([f"{h:g}", ghost, f"{t:g}", f"{error:.17g}"])
    print(f"wrote {OUT} ({len(found)} rows)", file=sys.stderr)


if __name__ == "__main__":
    main()
