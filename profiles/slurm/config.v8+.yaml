# SLURM workflow profile for demcal (snakemake-executor-plugin-slurm 2.8.0, Snakemake 9).
#
#   snakemake --workflow-profile profiles/slurm
#
# Cluster-agnostic defaults. Site settings (partition, account) and the flags a cluster
# without accounting needs (--slurm-status-command squeue --slurm-no-account) are described
# in docs/cluster.md.
executor: slurm
# SLURM jobs in the queue at the same time (a paper-scale training set has ~600 heap runs).
jobs: 100
# With a remote executor --cores does not limit the number of jobs; it caps the CPUs of one
# SLURM job: the threads of a rule and the width of a heap-run bundle (see groups below).
cores: 8
retries: 2
keep-going: true
rerun-incomplete: true
# Shared file systems show files written on a compute node late.
latency-wait: 60
show-failed-logs: true

# runtime in minutes, mem_mb in MB; cpus_per_task follows the rule's threads (1 unless a rule
# says otherwise). Site settings, add here or pass with --default-resources:
#   slurm_partition: "<partition>"   unset: the cluster's default partition (sinfo marks it *)
#   slurm_account: "<account>"       unset: the plugin asks sacctmgr for the user's default
default-resources:
  runtime: 30
  mem_mb: 1000
  cpus_per_task: threads

# heap_run keeps the runtime of its rule, max_wall_time / 60 * attempt + 5 minutes: the heap
# run stops itself at max_wall_time and records status timeout (exit 0, never retried); only a
# job SLURM kills at its time limit fails and is retried (retries: 2) with more time.
set-threads:
  train_nn: 2
  train_rf: 2
  candidates: 2
set-resources:
  heap_run:
    mem_mb: 1000
  drum_run:
    mem_mb: 1000
  train_nn:
    mem_mb: 4000
    runtime: 60 * attempt
  train_rf:
    mem_mb: 4000
    runtime: 60 * attempt
  candidates:
    mem_mb: 4000
    runtime: 60 * attempt

# Bundling: one SLURM job runs up to 8 heap runs of the same sample file, so the Snakemake
# start-up (~10 s per SLURM job) is paid once per bundle. The group name carries the sample
# file's wildcards: a bundle mixing sample files (e.g. GrainLearning iterations 0 and 1) would
# depend on itself and Snakemake refuses it. A bundle asks for min(8, cores) CPUs and runs
# its heap runs in layers of that width; its runtime is the sum of the layers' runtimes.
# The drum runs of a heap + drum study (config/heap_and_drum.yaml) are bundled the same way.
groups:
  heap_run: heaps_{material}_{study}_{set}
  drum_run: drums_{material}_{study}_{set}
group-components:
  heaps_{material}_{study}_{set}: 8
  drums_{material}_{study}_{set}: 8
