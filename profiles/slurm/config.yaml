# Run the study on a SLURM cluster (docs/study.md, "On a cluster (SLURM)"), from a login node, in a folder on a
# file system the compute nodes share:
#   snakemake --profile profiles/slurm [--configfile params/fine.yaml]
# Replace the account and partition below with yours. Needs snakemake-executor-plugin-slurm
# (pip install -e ".[cluster]").
executor: slurm
jobs: 50                # batch jobs queued or running at once
latency-wait: 60        # seconds to wait for a finished job's files to appear on a shared file system
rerun-incomplete: true  # a study killed on the login node resumes with the same command
retries: 1              # resubmit a job once (a node lost, a preemption) before reporting it failed
default-resources:
  slurm_account: "<account>"      # your SLURM account (sacctmgr show associations user=$USER)
  slurm_partition: "<partition>"  # a partition for jobs of a few minutes
  mem_mb_per_cpu: 2000
# Batch jobs of about two minutes of estimated work, four cores each (cases in worker processes):
# a job then costs far more than its scheduling. The table runs as its own job, each figure too.
config:
  batch_seconds: 120
  batch_threads: 4
  figure_jobs: 16
