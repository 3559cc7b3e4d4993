$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  demcal workflow configuration. This schema is the single source of defaults;
  config/README.md documents every key.
type: object
additionalProperties: false
properties:
  materials:
    description: Names of the materials to calibrate; each is <material_dir>/<name>.yaml.
    type: array
    items: {type: string, pattern: "^[A-Za-z0-9_-]+$"}
    minItems: 1
    default: [limestone]
  material_dir:
    description: Folder holding the material files (relative to the working directory).
    type: string
    default: config/materials
  seed:
    description: Master seed of every sampler, mixture, split and model of the run.
    type: integer
    minimum: 0
    default: 2026
  observables:
    description: >
      Measured observables the GrainLearning studies calibrate on, each taken from the
      material file's measurements: [heap_aor] (the heap test alone) or [heap_aor, drum_aor]
      (one heap and one drum run per sample, weighted by the material's weights; needs
      surrogate.enabled and reference.enabled false, see config/heap_and_drum.yaml).
    type: array
    items: {type: string, enum: [heap_aor, drum_aor]}
    minItems: 1
    uniqueItems: true
    default: [heap_aor]
  heap:
    description: Heap-test settings shared by every DEM run of the workflow.
    type: object
    additionalProperties: false
    default: {}
    properties:
      size_factor:
        description: >
          Calibration scale: pedestal radius in number-median diameters of most heap runs
          (cheap; 15 = the reference study's scale).
        type: number
        exclusiveMinimum: 0
        default: 8
      reference_scale:
        description: >
          Scale the workflow's answer is for (the reference study's heap: 15); the final
          combinations are rerun at it.
        type: number
        exclusiveMinimum: 0
        default: 15
      target_scale:
        description: >
          Scale the measured heap AoR belongs to: 'reference' (heap.reference_scale, the
          reference study's convention), a size factor larger than it, the lab heap's pedestal
          radius such as '25mm' (f = radius / the material's d_num50), or 'limit' (the large-heap
          limit). Beyond the reference scale the posterior, the reference stage and
          calibrated.yaml continue each combination's scale law to it, with the law's exponent
          uncertainty in the error model (docs/scale_transfer.md, "Target scale").
        type: [string, number]
        pattern: "^(reference|limit|[0-9]+([.][0-9]*)?mm)$"
        exclusiveMinimum: 0
        default: reference
      contact_law:
        description: >
          Contact law of the DEM engine (docs/contact_laws.md): 'linear' (MercuryDPM's linear
          spring-dashpot with rolling resistance and reversible adhesion) or 'hertz' (LIGGGHTS'
          hertz + tangential history + rolling_friction epsd2 + cohesion sjkr). A material file's
          own contact_law takes precedence. The drum takes the same key in `drum.contact_law`.
        type: string
        enum: [linear, hertz]
        default: linear
      adhesion_mass:
        description: >
          m_a of the adhesion limit F_max = Bo g m_a: 'mercurydpm' (rho 4/3 pi d50^3, as in
          MercuryDPM's CalibrationHeap, so Bond numbers transfer unchanged) or 'd50_particle'
          (rho pi d50^3 / 6, the weight of a d50 particle: 8x less force).
        type: string
        enum: [mercurydpm, d50_particle]
        default: mercurydpm
      dt_fraction:
        description: >
          Time step as a fraction of the collision time (the design's 1/20). The default run
          (config/config.yaml) steps at 0.1 with check_interval 500, so that the rest checks
          keep their simulated times: half a heap's cost, the AoR shifted by about its seed noise
          (docs/heap_test.md, "Time step").
        type: number
        exclusiveMinimum: 0
        maximum: 1
        default: 0.05
      check_interval:
        description: Steps between energy (rest) checks.
        type: integer
        minimum: 1
        default: 1000
      measure_window:
        description: Simulated time (s) over which the AoR is measured again after rest.
        type: number
        minimum: 0
        default: 0.05
      max_sim_time:
        description: Simulated-time limit of one heap run (s); beyond it the run is 'timeout'.
        type: number
        exclusiveMinimum: 0
        default: 1.0
      max_wall_time:
        description: Wall-time limit of one heap run (s); beyond it the run is 'timeout'.
        type: number
        exclusiveMinimum: 0
        default: 1800
      rest_ratio:
        description: At rest when E_kin < rest_ratio * E_ref.
        type: number
        exclusiveMinimum: 0
        default: 0.01
      fill_height:
        description: >
          Fill height H of the casing in pedestal radii (H = fill_height R; the reference
          protocol's 3). A lower fill inserts fewer grains but steepens the heap, so it is not
          a cost setting (docs/heap_test.md, "Fill height").
        type: number
        minimum: 1
        maximum: 10
        default: 3
      solid_fraction:
        description: Inserted solid volume / casing volume pi R^2 H.
        type: number
        exclusiveMinimum: 0
        maximum: 0.5
        default: 0.3
      max_overlap_fraction:
        description: >
          Overlap / smaller radius beyond which a run is 'unstable'. 0.75, not the design's 0.5:
          the falling column's landing in the fill reaches 0.51-0.63 at f = 30 with e >= 0.77
          (docs/heap_test.md, "Overlap threshold"); it only stops a run, so a stored run is
          reused under any threshold above its peak overlap.
        type: number
        exclusiveMinimum: 0
        maximum: 1
        default: 0.75
      rest_criterion:
        description: "'elastic' (E_kin < 0.01 E_ela, default) or 'potential'."
        type: string
        enum: [elastic, potential]
        default: elastic
      threads:
        description: Numba threads per heap run (keep 1 when Snakemake runs jobs in parallel).
        type: integer
        minimum: 1
        default: 1
  drum:
    description: >
      Settings of the drum runs (only used when observables lists drum_aor): any keys of
      src/demcal/schemas/drum.schema.yaml, i.e. the options of demcal drum (size_factor,
      steady_tolerance, measure_windows, max_sim_time, ...); a key left out takes that schema's
      default. Checked before any job like the other sections.
    type: object
    default: {}
  engine:
    description: How the DEM engine's kernels are compiled (docs/benchmarks.md, "Portable numerics").
    type: object
    additionalProperties: false
    default: {}
    properties:
      target:
        description: >
          Code-generation target of the numba kernels: portable = x86-64-v3 (AVX2 + FMA), the
          same bits on every such CPU, so mixed cluster nodes agree and share the run cache;
          host = tuned for the CPU each job runs on (recorded in every result as host:<cpu> and
          keyed in the run cache, so results of different CPUs never mix).
        type: string
        enum: [portable, host]
        default: portable
  grainlearning:
    description: Iterative Bayesian (GrainLearning-style) calibration.
    type: object
    additionalProperties: false
    default: {}
    properties:
      enabled: {type: boolean, default: true, description: Run this calibration family.}
      attempts:
        description: Named parameter ranges of the material file to calibrate, one study each.
        type: array
        items: {type: string}
        minItems: 1
        default: [default]
      samples_per_iteration:
        description: Heap runs per iteration.
        type: integer
        minimum: 2
        default: 16
      iterations:
        description: Maximum number of iterations (iteration 0 is the Halton design).
        type: integer
        minimum: 1
        maximum: 50
        default: 4
      min_iterations:
        description: Iterations always run before the sigma_tol early stop may end the study.
        type: integer
        minimum: 1
        default: 2
      sampler:
        description: Sampler of iteration 0.
        type: string
        enum: [halton, sobol, lhs, random]
        default: halton
      ess_target:
        description: Target effective sample size (fraction of the samples).
        type: number
        exclusiveMinimum: 0
        maximum: 1
        default: 0.3
      sigma_max:
        description: Upper bound of sigma for iteration 0.
        type: number
        exclusiveMinimum: 0
        default: 1.0e+6
      sigma_min:
        description: Lower bound of the sigma search.
        type: number
        exclusiveMinimum: 0
        default: 1.0e-12
      sigma_tol:
        description: Stop early when sigma falls below this value.
        type: number
        minimum: 0
        default: 1.0e-3
      max_components:
        description: Maximum Gaussian-mixture components (0 = samples/10 rounded).
        type: integer
        minimum: 0
        default: 0
      proposal_correction:
        description: "'none' (uniform proposal, GrainLearning default) or 'gmm'."
        type: string
        enum: [none, gmm]
        default: none
      tolerance:
        description: A run is a good combination when |AoR - target| <= tolerance (degrees).
        type: number
        exclusiveMinimum: 0
        default: 1.0
      aor_noise:
        description: >
          Seed-to-seed std of the simulated AoR (degrees; 0.8 = measured at f = 8). The
          posterior never uses a sigma below (aor_noise / target)^2; 0 = no floor.
        type: number
        minimum: 0
        maximum: 90
        default: 0.8
      drum_noise:
        description: >
          Seed-to-seed std of the simulated drum AoR (degrees; 0.49 = measured at the drum's
          default size_factor 10, docs/drum_test.md). With observables [heap_aor, drum_aor]
          the posterior never uses a sigma below the larger of the two observables' floors,
          (noise / target)^2 / W; 0 = no drum floor.
        type: number
        minimum: 0
        maximum: 90
        default: 0.49
      validation_candidates:
        description: Distinct GrainLearning combinations rerun with replicate seeds (K).
        type: integer
        minimum: 1
        default: 4
      validation_replicates:
        description: Packing seeds per GrainLearning validation candidate (new seeds).
        type: integer
        minimum: 1
        default: 2
  surrogate:
    description: Surrogate calibration (neural network and random forest).
    type: object
    additionalProperties: false
    default: {}
    properties:
      enabled: {type: boolean, default: true, description: Run this calibration family.}
      training_samples:
        description: Heap runs of the training set.
        type: integer
        minimum: 10
        default: 100
      sampler:
        description: Sampler of the training set.
        type: string
        enum: [lhs, random, sobol, halton]
        default: lhs
      validation_fraction:
        description: >
          Share of the splittable rows (training design, GrainLearning runs) held out to pick
          the model (NN architectures, RF hyperparameters). Active-learning rows always train.
        type: number
        exclusiveMinimum: 0
        maximum: 0.4
        default: 0.15
      test_fraction:
        description: >
          Share of the splittable rows held out for the reported error (test MAE and RMSE);
          never used to fit or pick a model.
        type: number
        exclusiveMinimum: 0
        maximum: 0.4
        default: 0.15
      nn_search_size:
        description: Number of MLP architectures tried (the paper tried 250).
        type: integer
        minimum: 1
        maximum: 250
        default: 12
      nn_ensemble:
        description: >
          The best architectures of the search (by validation MAE) kept as an ensemble; its
          mean is the prediction, its spread the NN's uncertainty.
        type: integer
        minimum: 1
        maximum: 250
        default: 5
      nn_epochs:
        description: Training epochs per MLP.
        type: integer
        minimum: 1
        maximum: 100000
        default: 50
      nn_batch_size:
        description: Adam mini-batch size.
        type: integer
        minimum: 1
        maximum: 100000
        default: 32
      nn_learning_rate:
        description: >
          Adam step size (0.01: on ~100 rows of a steep AoR response 0.001 leaves most nets
          under-fitted after 400 epochs; studies/nn_variants.py measures it on a finished run,
          its results are not kept as data in the repository).
        type: number
        exclusiveMinimum: 0
        maximum: 10
        default: 0.01
      nn_trend:
        description: >
          Polynomial trend fitted by least squares before the MLPs, which then model the
          residuals: 'quadratic' (15 terms, the forest's), 'linear' or 'none' (the default: the
          MLPs model the AoR itself).
        type: string
        enum: [none, linear, quadratic]
        default: none
      nn_inputs:
        description: >
          What the MLPs see of (e, mu_s, mu_r, Bo) in the unit box: 'log' (the default) maps
          mu_s, mu_r and Bo by log(u + 0.01), scaled to [0, 1], so the steep low-friction end
          gets the resolution it needs; 'linear': the unit values.
        type: string
        enum: [log, linear]
        default: log
      nn_uncertainty:
        description: >
          The NN's mean and uncertainty at a point: 'residual_gp' (the default) corrects the
          ensemble mean by a Gaussian process fitted to its residuals on the training rows and
          adds the GP's spread to the members' (small only where several rows agree);
          'ensemble': the members' mean and spread alone (members trained on the same rows can
          agree and be wrong, with a spread far below their error).
        type: string
        enum: [residual_gp, ensemble]
        default: residual_gp
      rf_trees:
        description: Trees of the random forest (their spread is the RF's uncertainty).
        type: integer
        minimum: 2
        maximum: 100000
        default: 200
      rf_max_depth:
        description: Maximum tree depth (0 = unlimited).
        type: integer
        minimum: 0
        maximum: 1000
        default: 0
      rf_min_samples_leaf:
        description: Fewest training rows per leaf.
        type: integer
        minimum: 1
        maximum: 100000
        default: 1
      rf_trend:
        description: >
          Polynomial trend fitted by least squares before the forest, which then models the
          residuals: 'quadratic' (15 terms), 'linear' or 'none' (a plain forest). A forest alone
          is piecewise constant and biased where the AoR is steep.
        type: string
        enum: [none, linear, quadratic]
        default: quadratic
      rf_search:
        description: >
          Choose max depth and leaf size among (unlimited, 12, 8) x (1, 2, 4) by the
          validation MAE instead of taking rf_max_depth and rf_min_samples_leaf.
        type: boolean
        default: false
      train_threads:
        description: Threads of a training or candidates job.
        type: integer
        minimum: 1
        maximum: 256
        default: 2
      nn_grid_points:
        description: Grid values per parameter for the NN (30 -> 810,000 combinations).
        type: integer
        minimum: 2
        maximum: 200
        default: 30
      rf_grid_points:
        description: Grid values per parameter for the RF (38 -> 2,085,136 combinations).
        type: integer
        minimum: 2
        maximum: 200
        default: 38
      grid_keep:
        description: >
          Grid points kept for candidate selection: those with the smallest |prediction -
          target| (the NN screens with its best member); uncertainty, failure probability and
          support are evaluated on these only.
        type: integer
        minimum: 1
        maximum: 10000000
        default: 50000
      grid_chunk:
        description: Grid points predicted per chunk (bounds the memory).
        type: integer
        minimum: 1
        maximum: 100000000
        default: 65536
      candidates:
        description: Distinct candidates validated per model and round (K).
        type: integer
        minimum: 1
        maximum: 10000
        default: 10
      candidate_rule:
        description: >
          'probability': rank grid points by the predicted probability that the validation
          succeeds (every replicate ok, replicate mean within validation_tolerance), from the
          model's mean and uncertainty, the seed noise and the failure classifier, among points
          near successful training runs; 'tolerance': |prediction - target| within
          tolerance_fraction * target (widened if needed), without the uncertainty.
        type: string
        enum: [probability, tolerance]
        default: probability
      pool_probability:
        description: >
          'probability' rule: the pool first holds the points with at least this predicted
          probability of a valid validation; the bar is lowered stepwise (the allowed shortfall
          1 - p grows x 1.25 per step) until K distinct points exist, so with a high start the
          candidates come from the best pool that holds K distinct points.
        type: number
        exclusiveMinimum: 0
        maximum: 1
        default: 0.95
      seed_noise:
        description: >
          Standard deviation (deg) of one heap run's AoR over packing seeds (measured 0.7-0.8
          at f = 8); part of the predictive spread of a replicate mean.
        type: number
        minimum: 0
        maximum: 90
        default: 0.8
      max_support_distance:
        description: >
          Candidates lie within this distance (unit box) of a successful run the model was
          fitted on, where it interpolates instead of extrapolating (2 = no limit).
        type: number
        exclusiveMinimum: 0
        maximum: 2
        default: 0.15
      max_failure_probability:
        description: >
          Grid points whose failure probability (classifier on the failed and ok runs) exceeds
          this are not candidates.
        type: number
        minimum: 0
        maximum: 1
        default: 0.5
      tolerance_fraction:
        description: >
          'tolerance' rule: candidate tolerance as a fraction of the target AoR (doubled until
          K distinct points exist).
        type: number
        exclusiveMinimum: 0
        maximum: 1
        default: 0.001
      min_distance:
        description: >
          Minimum scaled distance between candidates and from points validated before.
        type: number
        minimum: 0
        maximum: 2
        default: 0.05
      replicates:
        description: Packing seeds per validation candidate.
        type: integer
        minimum: 1
        maximum: 1000
        default: 2
      validation_tolerance:
        description: A candidate is valid when |mean DEM AoR - target| <= this (degrees).
        type: number
        exclusiveMinimum: 0
        maximum: 90
        default: 1.0
      active_learning_rounds:
        description: Extra rounds of retrain -> new candidates -> validation.
        type: integer
        minimum: 0
        default: 1
  reference:
    description: >
      The answer at the reference scale (heap.reference_scale): cheap-scale validated
      combinations are rerun there with several seeds, and the cheap-scale target is corrected
      by space mapping until enough of them hold (docs/scale_transfer.md).
    type: object
    additionalProperties: false
    default: {}
    properties:
      enabled: {type: boolean, default: true, description: Run the reference-scale stage.}
      scale_slope:
        description: >
          Prior slope b of tan(AoR) = a + b / f: the first cheap-scale target is
          atan(tan(measured) + b (1/size_factor - 1/reference_scale)), and the prior mean of the
          offset model (reference stage and posterior). The three default limestone runs of
          docs/evidence.md ("Default run") measured b = 1.98-2.12 on average over the 21-22
          combinations each ran at both f = 8 and 15 (range 0.85-3.33); the scale study
          measured 1.47-2.22 for its non-adhesive sets (docs/heap_test.md).
        type: number
        default: 2.1
      combinations:
        description: Distinct combinations rerun at the reference scale per round.
        type: integer
        minimum: 1
        default: 4
      replicates:
        description: Packing seeds per combination at the reference scale.
        type: integer
        minimum: 1
        default: 3
      required:
        description: Distinct combinations valid at the reference scale that end the stage.
        type: integer
        minimum: 1
        default: 3
      rounds:
        description: Maximum rounds (round 0 uses the prior target, later ones the measured offsets).
        type: integer
        minimum: 1
        maximum: 10
        default: 2
      spare:
        description: >
          Rounds after the first rerun only the combinations still needed to reach `required`
          plus this many spares (at most `combinations`): a round that found 2 of 3 reruns 2
          combinations, not 4.
        type: integer
        minimum: 0
        default: 1
      tolerance:
        description: Valid when abs(mean reference-scale AoR - measured AoR) <= this (degrees).
        type: number
        exclusiveMinimum: 0
        default: 1.0
      min_distance:
        description: Minimum scaled distance between combinations (unit box of surrogate_ranges).
        type: number
        minimum: 0
        default: 0.05
  check_scale:
    description: >
      The direct check at a large scale (docs/scale_transfer.md, "Direct check at a large
      scale"): the reference stage's best combinations (the recommended one first) rerun in
      a heap of size_factor, each with replicates new seeds; calibrated.yaml and .md report
      their AoR there beside the reference scale's. Off in the default run: one heap at
      f = 30 costs 400-1,100 s of CPU (docs/heap_test.md, "Large heaps"). Needs
      reference.enabled, and combinations at most reference.combinations.
    type: object
    additionalProperties: false
    default: {}
    properties:
      enabled:
        description: Run the direct check (true) or not (false).
        type: boolean
        default: false
      size_factor:
        description: >
          The check scale: pedestal radius in number-median diameters (larger than
          heap.reference_scale).
        type: number
        exclusiveMinimum: 0
        default: 30
      combinations:
        description: Combinations checked, the reference stage's best first.
        type: integer
        minimum: 1
        default: 2
      replicates:
        description: Packing seeds per checked combination.
        type: integer
        minimum: 1
        default: 2
      max_wall_time:
        description: >
          Wall-time limit of one check heap (s), in place of heap.max_wall_time; beyond it the
          run is 'timeout'.
        type: number
        exclusiveMinimum: 0
        default: 7200
  posterior:
    description: >
      The posterior of the parameters at the reference scale from every run of the material
      (docs/posterior.md): it decides calibrated.yaml's intervals and verdicts.
    type: object
    additionalProperties: false
    default: {}
    properties:
      enabled: {type: boolean, default: true, description: Compute the reference-scale posterior.}
      points:
        description: >
          Quasi-random points of the importance sampling per scramble (two scrambles; doubled
          up to 2^20 while the effective sample size is below 500).
        type: integer
        minimum: 1024
        maximum: 1048576
        default: 131072
      draws:
        description: Resampled posterior draws written for the corner plot and the candidates.
        type: integer
        minimum: 100
        default: 4000
      measurement_seeds:
        description: >
          Simulated packings the measured value stands for (the seed-noise term of the
          likelihood is divided by it): 1 for a real measurement, 3 in twin experiments whose
          "measurement" is a 3-seed DEM mean.
        type: integer
        minimum: 1
        default: 1
      scale_slope_std:
        description: >
          Standard deviation of the scale-law slope b, whose prior mean is
          reference.scale_slope: the uncertainty of the scale transfer where no reference run
          lies nearby (1.5: mean +- 2 std covers the slopes 1.47-4.7 of the scale study).
        type: number
        exclusiveMinimum: 0
        default: 1.5
      waves:
        description: >
          Refinement waves after the first posterior, at most (0 = none): each runs
          wave_draws plausible posterior draws (half spread over its high-density region, half
          where the emulator is least certain) once at the calibration scale (wave_reference_draws of them also at the reference scale),
          refits the emulator and the offset model and the posterior; the loop stops early
          when a wave's runs pass the predictive check at the calibration scale
          (docs/posterior.md).
        type: integer
        minimum: 0
        maximum: 10
        default: 3
      wave_draws:
        description: Calibration-scale heap runs per refinement wave (one packing seed each).
        type: integer
        minimum: 2
        default: 32
      wave_reference_draws:
        description: >
          Of a wave's points, how many are also run at the reference scale (one seed each):
          they pin the scale-transfer offset where the posterior lives.
        type: integer
        minimum: 1
        default: 6
      implausibility_cut:
        description: >
          A wave draws only among posterior draws with |measured - predicted reference AoR| /
          (the likelihood's std) <= this (history matching's implausibility).
        type: number
        exclusiveMinimum: 0
        default: 3.0
      check_draws:
        description: >
          Posterior predictive check: random draws of the final posterior rerun once at the
          reference scale with fresh seeds, their AoR set beside the measurement and the
          error model's predictive intervals in calibrated.yaml / .md (0 = no check).
        type: integer
        minimum: 0
        default: 8
  design:
    description: >
      Which measurement to make next (docs/design.md): for each candidate test, its runs on the
      surrogates' training design, its emulator, and the expected posterior after adding its
      measurement (interval widths, volume, branch separation), before anyone measures. Writes
      `results/<material>/design.yaml` / `.md` and a line in `calibrated.md`.
    type: object
    additionalProperties: false
    default: {}
    properties:
      enabled:
        description: >
          Run the design stage (needs `surrogate.enabled` and `posterior.enabled`: the
          candidates run on the surrogates' training design and are judged against the
          posterior).
        type: boolean
        default: false
      candidates:
        description: >
          Froude numbers of the candidate drum tests (every other setting from the `drum:`
          section); 0.06 is the drum's default. Each candidate costs one drum run per row of
          the training design (`surrogate.training_samples`), through the run cache: 256
          drum runs for the four defaults on the default run's 64 rows (docs/design.md,
          "Cost").
        type: array
        items: {type: number, exclusiveMinimum: 0, maximum: 1}
        minItems: 1
        uniqueItems: true
        default: [0.06, 0.03, 0.12, 0.24]
      truths:
        description: >
          "True" parameter sets drawn from the current posterior per candidate; each gets one
          simulated measurement (emulator mean + the likelihood's noise) and its reweighted
          posterior, averaged into the expected one.
        type: integer
        minimum: 20
        default: 200
      branches:
        description: >
          Branches the current solution set is cut into along its ridge (weighted 1-D k-means
          on the first principal component of the parameters the current measurements respond
          to, docs/design.md).
        type: integer
        minimum: 2
        maximum: 6
        default: 2
      separated_mass:
        description: >
          A test separates the branches for a simulated truth when the posterior after it puts
          at least this share of its mass on the truth's branch.
        type: number
        exclusiveMinimum: 0.5
        maximum: 1
        default: 0.9
      uncertainty:
        description: >
          Standard uncertainty (deg) of the candidate drum measurement; null = the material's
          `measurements.drum_aor.uncertainty` when it has one, else the material schema's
          default (0.5).
        type: [number, "null"]
        minimum: 0
        maximum: 30
        default: null
