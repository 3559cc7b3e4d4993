$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  A demcal material file (config/materials/<name>.yaml): bulk data, particle size distribution,
  measured angle(s) of repose and the parameter ranges to calibrate in. Checked by
  demcal.materials.load_material, which adds what a schema cannot express (strictly increasing
  PSD diameters, non-decreasing percentages, min <= max in every range, finite numbers,
  measured_aor or measurements.heap_aor given and equal when both are, one form per
  measurement, one kind per prior, at most three parameters fixed, each prior fitting its
  range).
  config/README.md documents every key with an example.
type: object
additionalProperties: false
required: [name, density, collision_time, psd, calibration_attempts, surrogate_ranges]
properties:
  name:
    description: Name of the material (used in titles and result files).
    type: string
    minLength: 1
  description:
    description: Free text (e.g. the product); optional; does not affect any heap run.
    type: string
  density:
    description: Particle (solid) density in kg/m^3.
    type: number
    exclusiveMinimum: 0
  collision_time:
    description: >
      Collision time t_c in s of two particles of the smallest diameter; sets the normal
      stiffness and damping with the restitution e (choose it well below sqrt(d / g)).
    type: number
    exclusiveMinimum: 0
  contact_law:
    description: >
      Optional: the contact law this material is calibrated with, 'linear' or 'hertz'
      (docs/contact_laws.md); it takes precedence over the config's heap.contact_law and
      drum.contact_law. Absent: the config's.
    type: string
    enum: [linear, hertz]
  youngs_modulus:
    description: >
      Optional, hertz law only: Young's modulus Y in Pa (LIGGGHTS' youngsModulus). Absent: the
      modulus for which two particles of the smallest diameter hitting at impact_velocity
      collide in collision_time, so that the hertz law's time step equals the linear law's
      (DEM practice softens Y far below the solid's; the AoR does not depend on Y while
      overlaps stay small).
    type: number
    exclusiveMinimum: 0
  poisson_ratio:
    description: Optional, hertz law only (LIGGGHTS' poissonsRatio).
    type: number
    exclusiveMinimum: -1
    exclusiveMaximum: 0.5
    default: 0.25
  impact_velocity:
    description: >
      Optional, hertz law only: the largest impact speed (m/s) expected in the material's tests;
      the time step is dt_fraction of the Hertz contact time of two smallest particles at this
      speed (Hertz contacts are shortest at the fastest impact). The default 0.5 covers the
      heap's free fall from its fill height H = 3R (sqrt(2 g H): 0.23-0.31 m/s at f = 8-15
      for limestone).
    type: number
    exclusiveMinimum: 0
    default: 0.5
  wall_friction:
    description: >
      Optional: the friction of the lab drum's walls against this material (e.g. a glass end
      wall), used by a drum with end_walls or drum_wall `frictional` (docs/drum_test.md).
      Absent: such walls take each combination's own mu_s and mu_r.
    type: object
    additionalProperties: false
    required: [sliding_friction, rolling_friction]
    properties:
      sliding_friction: {type: number, minimum: 0, description: the walls' sliding friction}
      rolling_friction: {type: number, minimum: 0, description: the walls' rolling friction}
  measured_aor:
    description: >
      Measured static angle of repose (degrees), the calibration target; required unless
      measurements.heap_aor gives it (both given: they must be equal).
    type: number
    exclusiveMinimum: 0
    exclusiveMaximum: 90
  measurements:
    description: >
      Optional: the measured observables, each with a value (or the repeats it is the mean of)
      and its weight in the filter's likelihood. Its keys are the one list of observable names
      (demcal.materials.OBSERVABLES, in this order); measured_aor alone means
      {heap_aor: {value: measured_aor, weight: 1}}.
    type: object
    additionalProperties: false
    minProperties: 1
    properties:
      heap_aor:
        description: Static angle of repose from the heap test (degrees).
        $ref: "#/$defs/measurement"
      drum_aor:
        description: Dynamic angle of repose from the rotating drum (degrees).
        $ref: "#/$defs/measurement"
  psd:
    description: >
      Particle size distribution: kind 'table' (measured cumulative volume percentages) or
      kind 'lognormal' (median and geometric standard deviation).
    type: object
    required: [kind]
    properties:
      kind:
        description: "'table' or 'lognormal'."
        type: string
        enum: [table, lognormal]
    allOf:
      - if: {required: [kind], properties: {kind: {const: table}}}
        then:
          description: A table of the cumulative volume distribution Q3(d).
          type: object
          additionalProperties: false
          required: [kind, diameters_um, cumulative_volume_percent]
          properties:
            kind: {description: "'table'.", const: table}
            diameters_um:
              description: Diameters (micrometres) of the measured points, strictly increasing.
              type: array
              minItems: 2
              items: {type: number, exclusiveMinimum: 0}
            cumulative_volume_percent:
              description: >
                Volume percentage of particles smaller than each diameter, non-decreasing, one
                per diameter; the first and last segments are extended linearly to 0 and 100 %.
              type: array
              minItems: 2
              items: {type: number, minimum: 0, maximum: 100}
      - if: {required: [kind], properties: {kind: {const: lognormal}}}
        then:
          description: A log-normal distribution, truncated at median x geometric_std^(+-3).
          type: object
          additionalProperties: false
          required: [kind, median_um, geometric_std, basis]
          properties:
            kind: {description: "'lognormal'.", const: lognormal}
            median_um:
              description: Median diameter in micrometres (of the distribution named by basis).
              type: number
              exclusiveMinimum: 0
            geometric_std:
              description: Geometric standard deviation (dimensionless).
              type: number
              exclusiveMinimum: 1
            basis:
              description: "Which distribution the median refers to: 'volume' (d50) or 'number'."
              type: string
              enum: [volume, number]
  calibration_attempts:
    description: >
      Named parameter ranges, one GrainLearning study each (the workflow's
      grainlearning.attempts picks them by name).
    type: object
    minProperties: 1
    propertyNames:
      description: An attempt name (letters, digits and '_', not starting with a digit).
      type: string
      pattern: "^[A-Za-z_][A-Za-z0-9_]*$"
    additionalProperties: {$ref: "#/$defs/ranges"}
  surrogate_ranges:
    description: The box of the surrogate training set and grids (also scales their inputs).
    $ref: "#/$defs/ranges"
  priors:
    description: >
      Optional: what is already known of a parameter (config/README.md, "Priors: what you
      already know"), per parameter one of {value: x} (fixed: not calibrated), {normal: {mean,
      std}} or {lognormal: {median, sigma}} (sigma: the std of the log), a normal or log-normal
      truncated to the parameter's range (surrogate_ranges, an attempt's box). A parameter left
      out keeps the uniform prior on its range. At most three parameters may be fixed.
    type: object
    additionalProperties: false
    properties:
      restitution:
        description: What is known of the restitution e (e.g. from a drop test).
        $ref: "#/$defs/prior"
      sliding_friction:
        description: What is known of the sliding friction mu_s (e.g. from a shear test).
        $ref: "#/$defs/prior"
      rolling_friction:
        description: What is known of the rolling friction mu_r.
        $ref: "#/$defs/prior"
      bond_number:
        description: What is known of the Bond number Bo (heap.adhesion_mass defines m_a).
        $ref: "#/$defs/prior"
$defs:
  prior:
    description: >
      One parameter's prior, exactly one of value, normal or lognormal (checked by the loader).
    type: object
    additionalProperties: false
    properties:
      value:
        description: >
          Fixed at this value (inside the parameter's range): every sample holds it, the
          posterior has it as a constant, calibrated.yaml writes it as given.
        type: number
      normal:
        description: A normal prior N(mean, std^2), truncated to the parameter's range.
        type: object
        additionalProperties: false
        required: [mean, std]
        properties:
          mean: {description: The mean (the parameter's unit)., type: number}
          std: {description: The standard deviation (> 0)., type: number, exclusiveMinimum: 0}
      lognormal:
        description: >
          A log-normal prior, log(theta) ~ N(log median, sigma^2), truncated to the parameter's
          range.
        type: object
        additionalProperties: false
        required: [median, sigma]
        properties:
          median: {description: The median (> 0)., type: number, exclusiveMinimum: 0}
          sigma:
            description: The standard deviation of log(theta) (> 0).
            type: number
            exclusiveMinimum: 0
  measurement:
    description: >
      One measured observable, stated in exactly one form (checked by the loader): value (with
      an optional uncertainty), repeats, or mean, std and count; weight goes with any. From
      repeats or their summary the value is their mean and the uncertainty the standard error
      of that mean, std / sqrt(n).
    type: object
    additionalProperties: false
    properties:
      value:
        description: The measured angle (degrees).
        type: number
        exclusiveMinimum: 0
        exclusiveMaximum: 90
      weight:
        description: >
          Relative importance in the likelihood (> 0; only ratios matter): the observable's
          variance is divided by it (GrainLearning's inv_obs_weight is 1 / weight).
        type: number
        exclusiveMinimum: 0
        default: 1
      uncertainty:
        description: >
          Standard uncertainty of the measured angle itself (degrees; repeatability of the
          test, reading of the slope), the eps_meas term of the reference-scale posterior's
          error model (docs/posterior.md). 0.5 deg: the repeatability usually quoted for a
          careful heap or drum test; put in your own when you have replicate measurements
          (or give them as repeats, or as mean, std and count).
        type: number
        minimum: 0
        maximum: 30
        default: 0.5
      repeats:
        description: >
          Instead of value: the individual results of n >= 2 repeats of the test (degrees);
          value = their mean, uncertainty = their sample std (ddof 1) / sqrt(n).
        type: array
        minItems: 2
        items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 90}
      mean:
        description: >
          Instead of value, with std and count: the mean of n repeats (degrees), the value.
        type: number
        exclusiveMinimum: 0
        exclusiveMaximum: 90
      std:
        description: >
          With mean and count: the sample standard deviation of the repeats (degrees, ddof 1);
          uncertainty = std / sqrt(count).
        type: number
        minimum: 0
      count:
        description: "With mean and std: the number n of repeats (>= 2)."
        type: integer
        minimum: 2
  ranges:
    description: "[min, max] of each of the four contact parameters (min <= max)."
    type: object
    additionalProperties: false
    required: [restitution, sliding_friction, rolling_friction, bond_number]
    properties:
      restitution:
        description: Coefficient of restitution e, [min, max] within [0, 1].
        type: array
        minItems: 2
        maxItems: 2
        items: {type: number, minimum: 0, maximum: 1}
      sliding_friction:
        description: Sliding friction mu_s, [min, max] with min >= 0.
        type: array
        minItems: 2
        maxItems: 2
        items: {type: number, minimum: 0}
      rolling_friction:
        description: Rolling friction mu_r, [min, max] with min >= 0.
        type: array
        minItems: 2
        maxItems: 2
        items: {type: number, minimum: 0}
      bond_number:
        description: Bond number Bo, [min, max] with min >= 0 (heap.adhesion_mass defines m_a).
        type: array
        minItems: 2
        maxItems: 2
        items: {type: number, minimum: 0}
