# demcal workflow configuration: what to calibrate, at which heap scales, with which budgets.
# A reduced budget that finishes within 35 min on a 2-core AVX2 machine (docs/evidence.md,
# "Default run"); config/paper.yaml has the reference study's. Every key and its default is in
# workflow/schemas/config.schema.yaml; see config/README.md.
materials: [limestone]
heap:
  size_factor: 8        # cheap scale of most runs (docs/heap_test.md: seed spread <= 1 deg)
  reference_scale: 15   # the answer is for the reference study's heap (docs/scale_transfer.md)
  dt_fraction: 0.1      # t_c / 10, not the design's t_c / 20: half the cost, AoR within seed
  check_interval: 500   # noise; rest checks at the same times (docs/heap_test.md, "Time step")
grainlearning:
  attempts: [default]
  samples_per_iteration: 12
  iterations: 4
  validation_candidates: 4
  validation_replicates: 2
surrogate:
  # The surrogates also train on every GrainLearning run (56 more rows), so the Latin
  # hypercube set is smaller than it would be alone.
  training_samples: 64
  nn_search_size: 12
  # ~85 training rows give 3 batches per epoch: 400 epochs give ~1,200 Adam steps
  # (50 epochs left the MLP near a constant on so few rows).
  nn_epochs: 400
  candidates: 6
  replicates: 2
  active_learning_rounds: 1
reference:
  combinations: 4       # reference-scale reruns per round, 3 seeds each
  replicates: 3
  required: 3
  rounds: 1             # one round: the posterior's waves and check run DEM at f = 15 where the answer lies
