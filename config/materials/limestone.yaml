# Eskal 150 limestone powder: the reference material of the heap-test calibration.
name: limestone
description: Eskal 150 limestone powder
density: 2761              # kg/m^3
collision_time: 6.8e-5     # s (well below the gravitational time sqrt(d/g))
measured_aor: 33.0         # degrees, static angle of repose from the heap test
psd:
  kind: table              # cumulative volume distribution, extended linearly to 0 and 100 %
  diameters_um: [97, 138, 194]
  cumulative_volume_percent: [10, 50, 90]
calibration_attempts:      # named ranges, each one a separate GrainLearning study
  default:    {restitution: [0.5, 1.0], sliding_friction: [0.0, 1.0], rolling_friction: [0.0, 1.0], bond_number: [0.0, 1.0]}
  narrowed:   {restitution: [0.5, 1.0], sliding_friction: [0.0, 0.5], rolling_friction: [0.0, 0.5], bond_number: [0.0, 0.5]}
  upper_half: {restitution: [0.0, 1.0], sliding_friction: [0.5, 1.0], rolling_friction: [0.5, 1.0], bond_number: [0.5, 1.0]}
surrogate_ranges: {restitution: [0.5, 1.0], sliding_friction: [1.0e-5, 1.0], rolling_friction: [1.0e-5, 1.0], bond_number: [1.0e-5, 1.0]}
