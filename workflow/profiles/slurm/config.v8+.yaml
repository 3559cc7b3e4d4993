# SLURM workflow profile for demcal (snakemake-executor-plugin-slurm 2.8.0, Snakemake >= 8).
#
#   snakemake --workflow-profile workflow/profiles/slurm
#
# Cluster-agnostic defaults: on a real cluster with accounting (sacct) only the partition and
# the account are site settings; see docs/cluster.md. A cluster without accounting (like the
# one-node test cluster of scripts/slurm/) also needs
#   --slurm-status-command squeue --slurm-no-account
executor: slurm
# Jobs submitted to SLURM at the same time (not cores): a paper-scale GrainLearning iteration
# has ~40 heap runs, a surrogate training set ~600.
jobs: 100
retries: 2
keep-going: true
rerun-incomplete: true
# Shared file systems report files late; 60 s is the common cluster setting.
latency-wait: 60
printshellcmds: true

# runtime in minutes, mem_mb in MB. Site settings, uncomment and fill in:
#   slurm_partition: "<partition>"   unset: the cluster's default partition (sinfo marks it *)
#   slurm_account: "<account>"       unset: the plugin asks sacctmgr for the user's default
default-resources:
  runtime: 30
  mem_mb: 1000
  cpus_per_task: threads

# Each retry of a job killed by SLURM for its time limit asks for more time
# (attempt is 1, 2, 3 with retries: 2). A heap run that hits its own simulated-time or
# stability limit exits 0 with status timeout/unstable: a recorded outcome, never retried.
set-threads:
  train_nn: 2
  train_rf: 2
set-resources:
  heap_run:
    cpus_per_task: 1
    mem_mb: 1000
    runtime: 60 * attempt
  train_nn:
    cpus_per_task: 2
    mem_mb: 4000
    runtime: 60 * attempt
  train_rf:
    cpus_per_task: 2
    mem_mb: 4000
    runtime: 60 * attempt

# Bundling: one SLURM job runs several heap runs, so the ~6-7 s Snakemake start-up inside each
# SLURM job is paid once per bundle. group-components is the number of heap runs per bundle;
# the bundle runs them in parallel and asks for components x 1 CPU, so keep it <= the CPUs of
# one node.
groups:
  heap_run: heaps
group-components:
  heaps: 8
