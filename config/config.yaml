# demcal workflow configuration: what to calibrate, at which heap scale, with which budgets.
# A reduced budget that finishes on a 2-core laptop (see README); config/paper.yaml has the
# reference study's. Every key and its default is in workflow/schemas/config.schema.yaml; see config/README.md.
materials: [limestone]
heap:
  size_factor: 8   # docs/heap_test.md: smallest f with a seed spread of the AoR <= 1 deg
grainlearning:
  attempts: [default]
  samples_per_iteration: 12
  iterations: 4
surrogate:
  training_samples: 80
  nn_search_size: 12
  # 64 training rows give 2 batches per epoch: 400 epochs give the ~800 Adam steps that
  # 50 epochs give on the paper's 600 rows (50 epochs here left the MLP near a constant).
  nn_epochs: 400
  candidates: 8
  replicates: 2
  active_learning_rounds: 1
