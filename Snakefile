"""The parametric study (README, "The study"): one job per case, then the table and the figures.

The config (params/study.yaml, or another with --configfile) names the cases; sphstudy.study checks
it against params/schema.yaml and builds every Case before any job starts. Case files are named by
Case.name(); the package version is a parameter of every case, so a new version reruns them.
"""
import re
import shlex
import sys
from pathlib import Path

import sphstudy
import yaml
from sphstudy import server, study

# Jobs run the package with Snakemake's own interpreter, which imports it above: no wrapper script
# (a pyenv shim alone costs 0.08 s a job) and no other environment.
SPHSTUDY = f"{shlex.quote(sys.executable)} -m sphstudy"


# A warm server runs the case jobs in workers forked from one process that has imported numpy,
# scipy and numba, so that a job costs ~0.2 s beyond its case instead of ~1.1 s (README, "Per-job
# overhead"). A job the server cannot take runs itself; SPHSTUDY_NO_SERVER=1 turns it off.
onstart:
    server.start("results/logs/server.log", threads=1)  # the case rule's threads


onsuccess:
    server.stop()


onerror:
    server.stop()

if not config:
    configfile: str(Path(workflow.basedir, "params", "study.yaml"))

try:
    STUDY = study.load_study(config, schema=Path(workflow.basedir, "params", "schema.yaml"))
except study.ConfigError as error:
    sys.exit(f"invalid study config: {error}")

CASES = {case.name(): case for case in STUDY.cases}
OUT = f"results/{STUDY.name}"
FIGURES = study.figure_files(STUDY.figures, STUDY.times)
CASE_FILES = expand("results/cases/{case}.nc", case=CASES)

wildcard_constraints:
    case="|".join(map(re.escape, CASES)),


rule all:
    input:
        f"{OUT}/errors.nc",
        [f"{OUT}/{file}" for files in FIGURES.values() for file in files],


rule warm_numba_cache:
    output:
        "results/numba_cache.warm",
    log:
        "results/logs/warm_numba_cache.log",
    shell:
        "{SPHSTUDY} warm > {log} 2>&1 && touch {output}"


rule case:
    input:
        ancient("results/numba_cache.warm"),  # its age never reruns a case; numba checks the source
    output:
        "results/cases/{case}.nc",
    log:
        "results/logs/cases/{case}.log",
    benchmark:
        "results/benchmarks/{case}.tsv"
    params:
        args=lambda wildcards: shlex.join(CASES[wildcards.case].cli_args()),
        version=sphstudy.__version__,
    threads: 1
    shell:
        "{SPHSTUDY} run {params.args} --threads {threads} --record-failure -o {output} > {log} 2>&1"


rule study_config:
    output:
        f"{OUT}/config.yaml",
    log:
        f"results/logs/{STUDY.name}/config.log",
    params:
        text=yaml.safe_dump(dict(config), sort_keys=False),  # rewritten when the config changes
    shell:
        "printf '%s' {params.text:q} > {output} 2> {log}"


rule table:
    input:
        config=rules.study_config.output[0],
        cases=CASE_FILES,
    output:
        table=f"{OUT}/errors.nc",
        csv=f"{OUT}/errors.csv",
        optimum=report(f"{OUT}/optimum.csv", category=STUDY.name, subcategory="tables"),
    log:
        f"results/logs/{STUDY.name}/table.log",
    shell:
        "{SPHSTUDY} table {input.config} --cases results/cases -o {output.table} --csv {output.csv}"
        " --optimum {output.optimum} > {log} 2>&1"


if FIGURES:

    rule figures:
        input:
            table=rules.table.output.table,
            cases=CASE_FILES,  # the contours read them; the timing reads their benchmarks
        output:
            [report(f"{OUT}/{file}", category=STUDY.name, subcategory="figures")
             for files in FIGURES.values() for file in files],
        log:
            f"results/logs/{STUDY.name}/figures.log",
        params:
            folder=lambda wildcards, output: Path(output[0]).parent,
            names=" ".join(FIGURES),
        shell:
            "{SPHSTUDY} figures {input.table} --cases results/cases --benchmarks results/benchmarks"
            " -o {params.folder} --only {params.names} > {log} 2>&1"
