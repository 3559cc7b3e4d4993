$schema: https://json-schema.org/draft/2020-12/schema
description: 'Settings of one drum test (demcal drum, demcal.drum.DrumConfig): the single source of
  their defaults and ranges, also of the workflow config''s drum: section (docs/drum_test.md).'
type: object
additionalProperties: false
properties:
  size_factor:
    description: 'f: drum radius max(f d50, 4 r_max), depth max(0.3 f d50, 2.4 r_max) (MercuryDPM''s
      CalibrationDrum at f = 15; default 10 from the seed-noise table of docs/drum_test.md)'
    type: number
    exclusiveMinimum: 0.0
    default: 10.0
  fill_fraction:
    description: solid volume of the particles / drum volume
    type: number
    exclusiveMinimum: 0.0
    maximum: 0.3
    default: 0.25
  froude:
    description: 'Froude number Fr: omega = Fr sqrt(g / R_drum)'
    type: number
    exclusiveMinimum: 0.0
    maximum: 1.0
    default: 0.06
  dt_fraction:
    description: time step as a fraction of the collision time
    type: number
    exclusiveMinimum: 0.0
    maximum: 0.2
    default: 0.05
  check_interval:
    description: time steps between samples of the signal
    type: integer
    minimum: 1
    default: 1000
  rest_ratio:
    description: settled when E_kin < X * E_ref
    type: number
    exclusiveMinimum: 0.0
    maximum: 1.0
    default: 0.01
  rest_criterion:
    description: E_ref of the settling test
    type: string
    enum:
    - elastic
    - potential
    default: elastic
  steady_window:
    description: length of the windows of the steadiness test, in drum revolutions
    type: number
    exclusiveMinimum: 0.0
    default: 0.1
  steady_tolerance:
    description: steady when the mean AoR of two successive windows differs by less (degrees; the
      lift at the start differs by 16 deg or more, docs/drum_test.md)
    type: number
    exclusiveMinimum: 0.0
    default: 2.0
  measure_windows:
    description: windows averaged into the AoR, the two that passed the steadiness test included
    type: integer
    minimum: 2
    default: 5
  aor_measure:
    description: 'which dynamic AoR the calibration uses (the drum_aor of the AoR tables):
      centre_of_mass (the angle of the bed''s centre of mass from the lowest point, the result''s
      aor) or surface (the slope of the free surface through the drum''s centre where the solid
      fraction falls to half of the bed''s, as a lab''s drum measures it, the result''s
      aor_surface); every run records both (docs/drum_test.md, "Measures")'
    type: string
    enum:
    - centre_of_mass
    - surface
    default: centre_of_mass
  surface_band:
    description: 'width of the band around the drum''s centre over which the surface measure fits
      its line, as a fraction of the drum diameter (|x| <= surface_band R; 0.5 = the middle half,
      clear of the curved head and toe of the bed, docs/drum_test.md)'
    type: number
    exclusiveMinimum: 0.0
    maximum: 1.0
    default: 0.5
  max_sim_time:
    description: limit on simulated time (s) -> timeout
    type: number
    exclusiveMinimum: 0.0
    default: 10.0
  max_wall_time:
    description: limit on wall time (s) -> timeout
    type: number
    exclusiveMinimum: 0.0
    default: 3600.0
  max_overlap_fraction:
    description: overlap / smaller radius beyond which the run is unstable
    type: number
    exclusiveMinimum: 0.0
    default: 0.5
  contact_law:
    description: contact law of the engine, 'linear' or 'hertz' (as the heap; a material file's own
      contact_law takes precedence)
    type: string
    enum:
    - linear
    - hertz
    default: linear
  adhesion_mass:
    description: m_a of F_max = Bo g m_a (as the heap)
    type: string
    enum:
    - mercurydpm
    - d50_particle
    default: mercurydpm
  threads:
    description: numba threads of the DEM engine
    type: integer
    minimum: 1
    default: 1
