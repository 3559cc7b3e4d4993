# GrainLearning calibration on two measurements at once: the heap's static AoR and the rotating
# drum's dynamic AoR (issue 14). Every sample of every iteration (and every validation replicate)
# is run in both tests with the same parameters and packing seed; the filter weighs the two
# observables by the material file's `measurements` weights. Run with
#   snakemake --cores 2 --configfile config/heap_and_drum.yaml
# (the keys set here override those of config/config.yaml, which the Snakefile loads first;
# keys set in neither take the schema defaults).
# The surrogates (config/config.yaml's settings) train one NN and one RF per observable (the drum
# models in results/<material>/surrogate/models/drum_aor/) and their candidates must meet both
# targets; the training design and every validation run both tests too. The reference-scale
# stage reruns the heap at reference_scale and the drum (one scale) with new seeds: a
# combination holds only when both tests meet their targets.
# See docs/drum_test.md, "Two tests in the workflow", and config/README.md.
materials: [limestone_drum]    # lists measurements.heap_aor and measurements.drum_aor
observables: [heap_aor, drum_aor]
heap:
  size_factor: 8
drum:                          # the drum schema's defaults, chosen from the seed-noise table
  size_factor: 10              # ~595 limestone particles, 13.5 s CPU per run, seed std 0.49 deg
  steady_tolerance: 2.0        # deg between two window means (docs/drum_test.md, Measurements)
  measure_windows: 5
  max_sim_time: 10.0
grainlearning:
  attempts: [default]
  samples_per_iteration: 12
  iterations: 4
  validation_candidates: 4
  validation_replicates: 2
