# A tiny but complete run of the workflow for the tests: small heaps, few samples, 2 iterations,
# a reference "scale" barely larger than the calibration one.
materials: [limestone]
seed: 7
heap:
  size_factor: 3
  reference_scale: 4
  measure_window: 0.01
  check_interval: 500
  max_sim_time: 1.0
  max_wall_time: 300
grainlearning:
  attempts: [default]
  samples_per_iteration: 5
  iterations: 2
  validation_candidates: 2
  validation_replicates: 2
surrogate:
  training_samples: 12
  nn_search_size: 2
  nn_epochs: 5
  rf_trees: 20
  train_threads: 1
  nn_grid_points: 6
  rf_grid_points: 6
  candidates: 2
  replicates: 2
  tolerance_fraction: 0.01
  active_learning_rounds: 1
reference:
  combinations: 2
  replicates: 2
  required: 1
  rounds: 2
posterior:
  waves: 2
  wave_draws: 3
  wave_reference_draws: 1
  check_draws: 2
check_scale:
  enabled: true
  size_factor: 5
  combinations: 1
  replicates: 2
  max_wall_time: 300
