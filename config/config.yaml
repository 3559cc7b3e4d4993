# demcal workflow configuration: what to calibrate, at which heap scale, with which budgets.
# Every key and its default is in workflow/schemas/config.schema.yaml; see config/README.md.
materials: [limestone]
heap:
  size_factor: 6
grainlearning:
  attempts: [default]
  samples_per_iteration: 16
  iterations: 4
surrogate:
  training_samples: 100
  nn_search_size: 12
  candidates: 10
  replicates: 2
  active_learning_rounds: 1
