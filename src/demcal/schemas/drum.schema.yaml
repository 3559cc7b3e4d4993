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
  build:
    description: 'scaled: MercuryDPM''s drum, its size from size_factor and its speed from froude;
      lab: a drum built like the lab''s, of radius_mm, depth_mm, turning at rpm, filled to
      fill_mass_g (or fill_fraction when 0), with end_walls and drum_wall as chosen
      (docs/drum_test.md, "A drum built like the lab''s")'
    type: string
    enum:
    - scaled
    - lab
    default: scaled
  radius_mm:
    description: 'lab drum: inner radius in mm (default: GranuTools'' GranuDrum cell, 84 mm across)'
    type: number
    exclusiveMinimum: 0.0
    default: 42.0
  depth_mm:
    description: 'lab drum: inner depth between the end walls in mm (default: the GranuDrum cell''s 20 mm)'
    type: number
    exclusiveMinimum: 0.0
    default: 20.0
  rpm:
    description: 'lab drum: rotation speed in revolutions per minute'
    type: number
    exclusiveMinimum: 0.0
    maximum: 600.0
    default: 10.0
  fill_mass_g:
    description: 'lab drum: mass of the sample in g, its solid volume mass / density; 0 = fill to
      fill_fraction of the drum volume instead'
    type: number
    minimum: 0.0
    default: 0.0
  end_walls:
    description: 'frictionless (MercuryDPM''s flat end walls) or frictional: end walls that turn
      with the drum with the material''s wall_friction (a glass window; absent: the particles''
      own mu_s and mu_r)'
    type: string
    enum:
    - frictionless
    - frictional
    default: frictionless
  drum_wall:
    description: 'rough: the cylinder''s friction max(1, mu_s), max(1, mu_r) (the pedestal''s
      rule, a roughened wall); frictional: the material''s wall_friction (absent: the
      particles'' own mu_s and mu_r)'
    type: string
    enum:
    - rough
    - frictional
    default: rough
  max_particles:
    description: 'a drum needing more particles is refused before any is inserted (a lab drum of
      a fine powder holds millions: use the scaled drum)'
    type: integer
    minimum: 1
    default: 200000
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
