# Local runs: `snakemake --cores 2` picks this profile up automatically
# (Snakemake reads profiles/default next to the Snakefile when no --workflow-profile is given;
# it does not look in workflow/profiles/ when the Snakefile is at the top level).
cores: 2
rerun-incomplete: true
keep-going: true
printshellcmds: false
show-failed-logs: true
latency-wait: 5
set-threads:
  train_nn: 2
  train_rf: 2
  candidates: 2
