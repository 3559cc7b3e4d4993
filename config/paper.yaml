# The reference study's scale and budgets. Use on a cluster:
#   snakemake --configfile config/paper.yaml --workflow-profile profiles/slurm
materials: [limestone, quartz_sand]
heap:
  size_factor: 15
  dt_fraction: 0.05     # the design's and the reference study's time step, t_c / 20
  check_interval: 1000
grainlearning:
  attempts: [default, narrowed, upper_half]
  samples_per_iteration: 40
  iterations: 4
surrogate:
  training_samples: 600
  nn_search_size: 250
  nn_epochs: 50
  candidates: 10
  replicates: 2
  active_learning_rounds: 1
