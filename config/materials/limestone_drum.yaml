# Limestone measured in two bulk tests: the heap's static AoR (as limestone.yaml) and a rotating
# drum's dynamic AoR, for config/heap_and_drum.yaml. The drum value is ILLUSTRATIVE, not a
# measurement (no drum measurement of Eskal 150 is at hand): replace it with your own. It is
# not reachable together with the heap's 33 deg (docs/drum_test.md, the last section), so
# config/heap_and_drum.yaml ends, correctly, without a recommendation until it is replaced.
name: limestone_drum
description: Eskal 150 limestone powder, heap and drum (the drum AoR is illustrative)
density: 2761              # kg/m^3
collision_time: 6.8e-5     # s (well below the gravitational time sqrt(d/g))
measured_aor: 33.0         # degrees, static angle of repose from the heap test
measurements:
  heap_aor: {value: 33.0, weight: 1.0}   # static AoR (heap test), degrees
  drum_aor: {value: 38.5, weight: 1.0}   # dynamic AoR (rotating drum, Fr 0.06), degrees
psd:
  kind: table              # cumulative volume distribution, extended linearly to 0 and 100 %
  diameters_um: [97, 138, 194]
  cumulative_volume_percent: [10, 50, 90]
calibration_attempts:      # named ranges, each one a separate GrainLearning study
  default:    {restitution: [0.5, 1.0], sliding_friction: [0.0, 1.0], rolling_friction: [0.0, 1.0], bond_number: [0.0, 1.0]}
surrogate_ranges: {restitution: [0.5, 1.0], sliding_friction: [1.0e-5, 1.0], rolling_friction: [1.0e-5, 1.0], bond_number: [1.0e-5, 1.0]}
