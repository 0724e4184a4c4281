# Loaded by Snakemake whenever no other --workflow-profile is given (a plain `snakemake --cores 2`).
# A run killed mid-job (SIGKILL, power loss) leaves that job's outputs marked incomplete; rerun
# them instead of stopping with IncompleteFilesException. Every job writes its outputs whole at
# its end, so a rerun reproduces exactly what the killed job would have written.
rerun-incomplete: true
