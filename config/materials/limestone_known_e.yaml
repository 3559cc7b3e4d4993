# Eskal 150 limestone (config/materials/limestone.yaml) for a user who already knows one
# parameter: the restitution fixed, as a drop test would give it. The value 0.6 is an example of
# such a prior, not a measurement of this powder; everything else is limestone's.
# Run it: snakemake --cores 2 --config materials='["limestone_known_e"]'
name: limestone_known_e
description: Eskal 150 limestone powder, restitution fixed by a prior (example value)
density: 2761              # kg/m^3
collision_time: 6.8e-5     # s (well below the gravitational time sqrt(d/g))
measured_aor: 33.0         # degrees, static angle of repose from the heap test
priors:
  restitution: {value: 0.6}  # fixed: never sampled, reported "fixed by the prior"
psd:
  kind: table              # cumulative volume distribution, extended linearly to 0 and 100 %
  diameters_um: [97, 138, 194]
  cumulative_volume_percent: [10, 50, 90]
calibration_attempts:      # named ranges, each one a separate GrainLearning study
  default:    {restitution: [0.5, 1.0], sliding_friction: [0.0, 1.0], rolling_friction: [0.0, 1.0], bond_number: [0.0, 1.0]}
surrogate_ranges: {restitution: [0.5, 1.0], sliding_friction: [1.0e-5, 1.0], rolling_friction: [1.0e-5, 1.0], bond_number: [1.0e-5, 1.0]}
