# Snakemake's default workflow profile (found next to the Snakefile; skip with --workflow-profile none).
rerun-incomplete: true  # a killed study resumes with the next `snakemake`, remaking half-written outputs
cores: all              # `snakemake` alone uses every core; -j2 on the command line overrides it
show-failed-logs: true  # print the log of a failed job
keep-incomplete: true   # a failed or interrupted batch keeps the case files it finished (each written whole, atomically)
