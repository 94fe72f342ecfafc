"""The parametric study (README, "The study"): the config's cases in batches, then the table and the figures.

The config (params/study.yaml, or another with --configfile) names the cases; sphstudy.study.configs
checks it against params/schema.yaml and builds every Case before any job starts. Each batch is one job,
`sphstudy batch <its case files>`: the file names say the cases (sphstudy.running.batch), so a batch's
command, parameters and inputs are the same for every batch, and Snakemake reruns one only when a
file of it is missing or outdated. The package version is a parameter of every batch, so a new
version reruns them. A batch that runs again keeps the files of it that are finished and current
(sphstudy.running.batch.finished: written by this very code) and runs only its other cases: its files are
marked ``update``, so that Snakemake leaves them in place. The case files are inputs of the target,
so a deleted one reruns its case.

`snakemake --report results/report.html` (after a run) gathers the figures and tables with their
captions (report/) into one document.
"""
import os
import sys
from pathlib import Path

import sphstudy
import yaml
from snakemake.settings.types import DeploymentMethod
from sphstudy.running import batch, reference
from sphstudy.study import configs, figures
from sphstudy.cases import cost
from sphstudy.scenes import SCENES


# The software of every job under `snakemake --sdm conda` (a rule's conda directive; a global one
# would install it into Snakemake's own process); without --sdm conda, this interpreter's.
ENVIRONMENT = "envs/sphstudy.yaml"

# How a job runs the package: in its conda environment, that environment's python with this
# repository's src on the path; otherwise Snakemake's own interpreter, which imports it above.
# Not a parameter of the jobs: the shell commands read both from the environment (set here, and
# again by each cluster job, which re-reads this file), so that the command Snakemake records is the
# same text under any interpreter or checkout path and a new venv reruns nothing. The package
# version is a parameter of the batches: a new version reruns them.
if DeploymentMethod.CONDA in workflow.deployment_settings.deployment_method:
    os.environ["SPHSTUDY_PYTHON"] = "python"
    os.environ["SPHSTUDY_PYTHONPATH"] = str(Path(workflow.basedir, "src"))
else:
    os.environ["SPHSTUDY_PYTHON"] = sys.executable
    os.environ["SPHSTUDY_PYTHONPATH"] = os.environ.get("PYTHONPATH", "")
SPHSTUDY = 'PYTHONPATH="$SPHSTUDY_PYTHONPATH" "$SPHSTUDY_PYTHON" -m sphstudy'


envvars:
    "SPHSTUDY_PYTHON",
    "SPHSTUDY_PYTHONPATH",


# Without --configfile the default study is read, and --config KEY=VALUE overrides keys of it.
DEFAULT_CONFIG = str(Path(workflow.basedir, "params", "study.yaml"))
if not workflow.overwrite_configfiles:

    configfile: DEFAULT_CONFIG


# Execution settings, not part of the study (docs/study.md, "How it runs"): estimated seconds of
# work per batch, cores per batch job, and how many jobs draw the figures. Fixed numbers, not the
# cores at hand, so that a cluster job re-reading this file makes the same rules.
EXECUTION = {"batch_seconds": batch.TARGET_SECONDS, "batch_threads": 1, "figure_jobs": 2}


def execution_setting(settings, key):
    """The execution setting ``key`` of ``settings``, checked: a number > 0 (batch_seconds) or a
    whole number >= 1."""
    value = settings.get(key, EXECUTION[key])
    whole = key != "batch_seconds"
    if isinstance(value, bool) or not isinstance(value, int if whole else (int, float)) or not (
            value >= 1 if whole else 0 < value < float("inf")):
        raise configs.ConfigError(f"{key} = {value!r}: must be " + (
            "a whole number >= 1" if whole else "a number of seconds > 0"))
    return value


# One reading of the config: Snakemake has already parsed the files into `config` (YAML 1.1,
# duplicate keys kept), so the study is built from the files the user named, read again strictly
# (strict_yaml.StrictLoader), with the --config overrides on top (configs.read_configs).
try:
    RAW_CONFIG = configs.read_configs(
        [str(path) for path in workflow.overwrite_configfiles] or [DEFAULT_CONFIG],
        dict(workflow.config_settings.config))
    BATCH_SECONDS = float(execution_setting(RAW_CONFIG, "batch_seconds"))
    BATCH_THREADS = execution_setting(RAW_CONFIG, "batch_threads")
    FIGURE_JOBS = execution_setting(RAW_CONFIG, "figure_jobs")
    STUDY_CONFIG = {k: v for k, v in RAW_CONFIG.items() if k not in EXECUTION}
    STUDY = configs.load_study(STUDY_CONFIG, schema=Path(workflow.basedir, "params", "schema.yaml"))
except (configs.ConfigError, ValueError) as error:
    sys.exit(f"invalid study config: {error}")

OUT = f"results/{STUDY.name}"
# The report speaks of the study's own scene: each caption is its scene's where it has one.
SCENE_NAMES = {case.scene for case in STUDY.cases}


def caption(name):
    return figures.caption(name, SCENE_NAMES, workflow.basedir)


report: caption("workflow")

FIGURES = figures.figure_files(STUDY.figures, STUDY.times)
# Each study has its own case files, logs and benchmarks: running, forcing or interrupting one
# config never rewrites or deletes a file another config made (docs/study.md, "What is shared").
CASES = f"{OUT}/cases"
LOGS = f"results/logs/{STUDY.name}"
BENCHMARKS = f"results/benchmarks/{STUDY.name}"
CASE_FILES = [f"{CASES}/{case.name()}.nc" for case in STUDY.cases]
# The converged references of the cases of scenes without a closed form (the cellular flow), one
# per physical case, each computed once by its own job and read by every case that shares it.
REFERENCES = f"{OUT}/references"


def references_of(cases):
    """The reference files the cases are measured against (sphstudy.running.reference)."""
    return sorted({f"{REFERENCES}/{reference.reference_case(case).name()}.nc" for case in cases
                   if not SCENES[case.scene].has_exact})


def planned(cases):
    """The batches (batch.plan) of each group of cases that share their references, so that a
    batch waits only for its own: batch_<k> where no case needs one, batch_<group>_<k> else."""
    groups = {}
    for case in cases:
        groups.setdefault(tuple(references_of([case])), []).append(case)
    if len(groups) == 1:
        return batch.plan(cases, BATCH_SECONDS)
    return {f"batch_{group}_{name.split('_')[1]}": batched for group, members in enumerate(groups.values())
            for name, batched in batch.plan(members, BATCH_SECONDS).items()}


BATCHES = planned(STUDY.cases)


rule all:
    input:
        CASE_FILES,  # so that a missing case file reruns its batch, though the table is newer
        f"{OUT}/errors.nc",
        [f"{OUT}/{file}" for files in FIGURES.values() for file in files],
        [f"{OUT}/h_opt.csv"] if STUDY.optimise else [],


for name, cases in BATCHES.items():

    rule:
        name:
            name
        input:
            references_of(cases),
        output:
            # updated, not deleted before the job: the batch keeps its finished files
            [update(f"{CASES}/{case.name()}.nc") for case in cases],
        conda:
            ENVIRONMENT
        log:
            f"{LOGS}/batches/{name}.log",
        benchmark:
            f"{BENCHMARKS}/batches/{name}.tsv"
        params:
            version=sphstudy.__version__,
            # allow_large is in no file name: the batch is told when a case of it allows it
            large="--allow-large" if any(case.allow_large for case in cases) else "",
        threads: BATCH_THREADS
        resources:
            # minutes and MB for a cluster's scheduler, from the cost model with a wide margin
            runtime=max(10, round(3 * sum(map(cost.estimated_seconds, cases)) / 60)),
        shell:
            f'SPHSTUDY_REFERENCES="{REFERENCES}" {SPHSTUDY} batch --jobs {{threads}} {{params.large}} '
            "{output} > {log} 2>&1"


rule reference:
    # first: the slowest of them sets the study's wall time, and the batches wait for theirs
    priority: 10
    output:
        f"{REFERENCES}/{{reference}}.nc",
    conda:
        ENVIRONMENT
    log:
        f"{LOGS}/references/{{reference}}.log",
    benchmark:
        f"{BENCHMARKS}/references/{{reference}}.tsv"
    resources:
        # minutes for a cluster's scheduler, from the spectral solve's estimate with a wide margin
        runtime=lambda wildcards: max(10, round(3 * reference.estimated_seconds(wildcards.reference) / 60)),
    shell:
        f"{SPHSTUDY} reference {{wildcards.reference}} -o {{output}} > {{log}} 2>&1"


# A case file that no batch of this config makes stops the planning with a hint on how to make it,
# in place of Snakemake's bare "no rule to produce".
rule not_in_study:
    input:
        lambda wildcards: batch.not_in_study(wildcards.case, STUDY.name, CASES),
    output:
        f"{CASES}/{{case}}.nc",
    wildcard_constraints:
        case=batch.names_other_than(STUDY.cases),
    conda:
        ENVIRONMENT
    log:
        f"{LOGS}/not_in_study/{{case}}.log",
    shell:
        "exit 1"


rule study_config:
    output:
        f"{OUT}/config.yaml",
    conda:
        ENVIRONMENT
    log:
        f"{LOGS}/config.log",
    params:
        text=yaml.safe_dump(STUDY_CONFIG, sort_keys=False),  # rewritten when the config changes
    shell:
        "printf '%s' {params.text:q} > {output} 2> {log}"


rule table:
    input:
        config=rules.study_config.output[0],
        cases=CASE_FILES,
    output:
        table=f"{OUT}/errors.nc",
        csv=report(f"{OUT}/errors.csv", caption=caption("errors"), category=STUDY.name,
                   subcategory="tables"),
        # in the report where the table has a grid over h_over_dx, else it is empty and left out
        optimum=report(f"{OUT}/optimum.csv", caption=caption("optimum"), category=STUDY.name,
                       subcategory="tables") if "h_over_dx" in STUDY.grid_axes else f"{OUT}/optimum.csv",
    conda:
        ENVIRONMENT
    log:
        f"{LOGS}/table.log",
    params:
        cases=lambda wildcards, output: Path(output.table).parent / "cases",  # CASES
    shell:
        f"{SPHSTUDY} table {{input.config}} --cases {{params.cases}} -o {{output.table}} --csv {{output.csv}}"
        " --optimum {output.optimum} > {log} 2>&1"


# The optimum refined by root finding on real runs (a config's `optimise: true`).
rule optimise:
    input:
        table=rules.table.output.table,
    output:
        report(f"{OUT}/h_opt.csv", caption=caption("h_opt"), category=STUDY.name,
               subcategory="tables"),
    conda:
        ENVIRONMENT
    log:
        f"{LOGS}/optimise.log",
    threads: 4
    shell:
        f"{SPHSTUDY} optimise {{input.table}} -o {{output}} --jobs {{threads}} > {{log}} 2>&1"


# The figures, drawn in parallel: FIGURE_JOBS jobs, each drawing several figures in one process
# (figures.jobs); the SLURM profile asks for one job per figure.
for job, names in figures.jobs(FIGURES, FIGURE_JOBS).items():

    rule:
        name:
            job
        input:
            table=rules.table.output.table,
            cases=CASE_FILES if any(figures.FIGURES[name].reads_cases for name in names) else [],
            # the refined optimum, drawn by the figures that draw it when the study has one
            refined=[rules.optimise.output[0]] if STUDY.optimise and any(
                figures.FIGURES[name].refined for name in names) else [],
        output:
            [report(f"{OUT}/{file}", caption=caption(figure), category=STUDY.name,
                    subcategory="figures") for figure in names for file in FIGURES[figure]],
        conda:
            ENVIRONMENT
        log:
            f"{LOGS}/{job}.log",
        params:
            cases=lambda wildcards, output: Path(output[0]).parent / "cases",  # CASES
            folder=lambda wildcards, output: Path(output[0]).parent,
            names=" ".join(names),
            refined=lambda wildcards, input: f"--refined {input.refined}" if input.refined else "",
        shell:
            f"{SPHSTUDY} figures {{input.table}} --cases {{params.cases}} -o {{params.folder}}"
            " --only {params.names} {params.refined} > {log} 2>&1"
