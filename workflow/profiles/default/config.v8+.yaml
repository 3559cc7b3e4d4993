# Local runs: `snakemake --cores 2` picks this profile up automatically
# (Snakemake reads workflow/profiles/default when no --profile is given).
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
