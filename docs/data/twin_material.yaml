# Twin experiment (docs/drum_test.md): limestone whose "measurements" are the simulated heap AoR
# (f = 8) and drum AoR (f = 10) of the ground truth e 0.81, mu_s 0.135, mu_r 0.43, Bo 0.054,
# mean of seeds 101-103.
name: twin
description: twin experiment, simulated measurements of a known combination
density: 2761              # kg/m^3
collision_time: 6.8e-5     # s (well below the gravitational time sqrt(d/g))
measured_aor: 36.61        # heap AoR of the truth at f = 8 (3 seeds)
measurements:
  heap_aor: {value: 36.61, weight: 1.0}
  drum_aor: {value: 31.93, weight: 1.0}
psd:
  kind: table              # cumulative volume distribution, extended linearly to 0 and 100 %
  diameters_um: [97, 138, 194]
  cumulative_volume_percent: [10, 50, 90]
calibration_attempts:      # named ranges, each one a separate GrainLearning study
  default:    {restitution: [0.5, 1.0], sliding_friction: [0.0, 1.0], rolling_friction: [0.0, 1.0], bond_number: [0.0, 1.0]}
surrogate_ranges: {restitution: [0.5, 1.0], sliding_friction: [1.0e-5, 1.0], rolling_friction: [1.0e-5, 1.0], bond_number: [1.0e-5, 1.0]}
